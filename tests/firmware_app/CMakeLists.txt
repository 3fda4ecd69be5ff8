swarm_add_test(firmware_app_test
  SOURCES command_line_test.cpp
  LINKS swarm::firmware
  LABELS firmware_app)
# Own executable: it links the counting operator new/delete of tests/support.
swarm_add_test(firmware_app_store_test
  SOURCES population_store_test.cpp population_snapshot_test.cpp
  LINKS swarm::firmware swarm::test_allocation_counter
  LABELS firmware_app)
