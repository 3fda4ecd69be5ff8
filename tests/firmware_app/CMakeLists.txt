swarm_add_test(firmware_app_test
  SOURCES command_line_test.cpp firmware_config_test.cpp
  LINKS swarm::firmware
  LABELS firmware_app)
target_compile_definitions(firmware_app_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Own executables: they link the counting operator new/delete of tests/support.
swarm_add_test(firmware_app_store_test
  SOURCES population_store_test.cpp population_snapshot_test.cpp
  LINKS swarm::firmware swarm::test_allocation_counter
  LABELS firmware_app)
swarm_add_test(firmware_app_loop_test
  SOURCES control_loop_test.cpp
  LINKS swarm::firmware swarm::test_allocation_counter
  LABELS firmware_app)
# Loop timing: histogram, absolute-deadline wake-up (sleeps about 0.3 s in
# all), real-time set-up and its fall-backs (forks an unprivileged child).
swarm_add_test(firmware_app_timing_test
  SOURCES loop_timing_test.cpp
  LINKS swarm::firmware swarm::test_allocation_counter Threads::Threads
  LABELS firmware_app)
# firmware_app as a process (through the emulator in cross builds).
swarm_add_test(firmware_app_process_test
  SOURCES firmware_process_test.cpp
  LINKS swarm::firmware
  LABELS firmware_app:multiprocess
  TIMEOUT 300)
add_dependencies(firmware_app_process_test firmware_app)
# The emulator command (a list) joined with "|": a ";" would split the definition.
string(REPLACE ";" "|" swarm_test_emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
target_compile_definitions(firmware_app_process_test PRIVATE
  FIRMWARE_APP_PATH="$<TARGET_FILE:firmware_app>"
  SWARM_TEST_EMULATOR="${swarm_test_emulator}")
# Two firmware_app processes in one swarm over Fast DDS (swarm/state, rules).
if(SWARM_WITH_DDS)
  find_package(nlohmann_json 3.10 REQUIRED)
  swarm_add_test(firmware_app_swarm_test
    SOURCES firmware_swarm_test.cpp
    LINKS swarm::firmware nlohmann_json::nlohmann_json
    LABELS "firmware_app;dds;multiprocess;host-only"
    ENVIRONMENT ${SWARM_DDS_TEST_ENVIRONMENT}
    TIMEOUT 180)
  add_dependencies(firmware_app_swarm_test firmware_app swarm_dds)
  target_compile_definitions(firmware_app_swarm_test PRIVATE
    FIRMWARE_APP_PATH="$<TARGET_FILE:firmware_app>"
    SWARM_MAKE_SWARM_SECURITY="${PROJECT_SOURCE_DIR}/scripts/make-swarm-security.sh"
    SWARM_DDS_PATH="$<TARGET_FILE:swarm_dds>"
    SWARM_TEST_EMULATOR="${swarm_test_emulator}"
    SWARM_PROFILES_FILE="${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml")
endif()
