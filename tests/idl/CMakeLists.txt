swarm_add_test(idl_round_trip_test
  SOURCES round_trip_test.cpp
  LINKS swarm::idl swarm::transport
  LABELS "idl;dds;host-only"
  ENVIRONMENT ${SWARM_DDS_TEST_ENVIRONMENT}
  TIMEOUT 60)
