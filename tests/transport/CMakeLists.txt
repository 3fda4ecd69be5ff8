swarm_add_test(transport_test
  SOURCES rule_validation_test.cpp
  LINKS swarm::transport
  LABELS transport)
