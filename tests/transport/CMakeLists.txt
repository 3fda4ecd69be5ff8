swarm_add_test(transport_test
  SOURCES rule_validation_test.cpp
  LINKS swarm::transport
  LABELS transport)

# SwarmNode over Fast DDS in one process (loopback-only profile).
swarm_add_test(swarm_node_test
  SOURCES swarm_node_test.cpp
  LINKS swarm::transport swarm::test_allocation_counter
  LABELS "transport;dds;host-only"
  ENVIRONMENT ${SWARM_DDS_TEST_ENVIRONMENT}
  TIMEOUT 120)
target_compile_definitions(swarm_node_test PRIVATE
  SWARM_PROFILES_FILE="${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml")
