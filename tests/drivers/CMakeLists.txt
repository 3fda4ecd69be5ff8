# Device codecs, the sensor-array and motor drivers: pure, no ports.
swarm_add_test(drivers_codec_test
  SOURCES range_frame_test.cpp frame_codecs_test.cpp frame_id_test.cpp range_sensor_array_test.cpp
          motor_driver_test.cpp
  LINKS swarm::drivers swarm::test_allocation_counter
  LABELS drivers)

# candump log format: write, parse, replay.
swarm_add_test(drivers_candump_test
  SOURCES candump_log_test.cpp
  LINKS swarm::drivers swarm::test_allocation_counter
  LABELS drivers)
target_compile_definitions(drivers_candump_test PRIVATE SWARM_DRIVERS_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")

# CAN ports: error frames, SocketCAN over an injected descriptor (and vcan0
# when it exists), the simulated bus in one process.
swarm_add_test(drivers_port_test
  SOURCES bus_error_test.cpp socketcan_port_test.cpp sim_can_bus_test.cpp can_path_allocation_test.cpp
  LINKS swarm::drivers swarm::test_allocation_counter
  LABELS drivers)

# Three processes on one simulated bus: ordering, loopback, join and leave,
# fault injection counts.
swarm_add_test(drivers_multiprocess_test
  SOURCES sim_can_bus_multiprocess_test.cpp
  LINKS swarm::drivers
  LABELS drivers multiprocess)

# swarm_can end to end on a simulated bus: send, dump, record, replay, bad input.
add_test(NAME swarm_can_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/swarm_can_cli_test.sh $<TARGET_FILE:swarm_can>)
# host-only: the script runs the binary itself, not through the emulator.
set_tests_properties(swarm_can_cli PROPERTIES LABELS "drivers:multiprocess:host-only" TIMEOUT 120)
