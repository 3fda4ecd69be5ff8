swarm_add_test(firmware_app_test
  SOURCES command_line_test.cpp
  LINKS swarm::firmware
  LABELS firmware_app)
