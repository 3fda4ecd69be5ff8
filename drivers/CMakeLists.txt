# drivers: CAN ports and device codecs. Depends on Linux headers only.
swarm_folder_library(drivers
  SOURCES
    src/decode_error.cpp
    src/bus_error.cpp
    src/can_port.cpp
    src/socketcan_port.cpp
    src/sim_can_bus.cpp
    src/range_frame.cpp
    src/pose_frame.cpp
    src/motor_frame.cpp
    src/sync_frame.cpp
    src/heartbeat_frame.cpp
    src/range_sensor_array.cpp
    src/motor_driver.cpp
    src/candump_log.cpp
  PUBLIC_LINKS Threads::Threads)

# swarm_can: what can-utils (candump, cansend, canplayer) is for a SocketCAN
# interface, for the simulated bus too.
add_executable(swarm_can tools/swarm_can.cpp)
find_package(CLI11 REQUIRED)
target_link_libraries(swarm_can PRIVATE swarm::drivers CLI11::CLI11 swarm::warnings)
