swarm_add_test(firmware_app_test
  SOURCES command_line_test.cpp firmware_config_test.cpp
  LINKS swarm::firmware
  LABELS firmware_app)
target_compile_definitions(firmware_app_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
