# firmware_app: the onboard program. May use core, drivers and transport;
# nothing includes firmware_app.
set(firmware_links swarm::core swarm::drivers)
if(SWARM_WITH_DDS)
  list(APPEND firmware_links swarm::transport)
endif()
swarm_folder_library(firmware
  SOURCES
    src/command_line.cpp
    src/loop_timing.cpp
  PUBLIC_LINKS ${firmware_links}
  PRIVATE_LINKS Threads::Threads)
target_compile_definitions(swarm_firmware PRIVATE SWARM_VERSION="${PROJECT_VERSION}")

add_executable(firmware_app src/main.cpp)
target_link_libraries(firmware_app PRIVATE swarm::firmware swarm::warnings)
