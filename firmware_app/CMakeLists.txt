# firmware_app: the onboard program. May use core, drivers and transport;
# nothing includes firmware_app.
set(firmware_links swarm::core swarm::drivers)
if(SWARM_WITH_DDS)
  list(APPEND firmware_links swarm::transport)
endif()
swarm_folder_library(firmware
  SOURCES
    src/command_line.cpp
    src/control_loop.cpp
    src/firmware_config.cpp
    src/loop_report.cpp
    src/loop_timing.cpp
    src/population_store.cpp
  PUBLIC_LINKS ${firmware_links}
  PRIVATE_LINKS swarm::yaml_cpp Threads::Threads)
target_compile_definitions(swarm_firmware PRIVATE SWARM_VERSION="${PROJECT_VERSION}")

find_package(nlohmann_json 3.10 REQUIRED)
target_link_libraries(swarm_firmware PRIVATE nlohmann_json::nlohmann_json)

add_executable(firmware_app src/main.cpp)
target_link_libraries(firmware_app PRIVATE swarm::firmware swarm::warnings)
if(SWARM_WITH_DDS)
  target_compile_definitions(firmware_app PRIVATE SWARM_FIRMWARE_WITH_DDS=1)
else()
  target_compile_definitions(firmware_app PRIVATE SWARM_FIRMWARE_WITH_DDS=0)
endif()
