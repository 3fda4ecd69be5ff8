swarm_add_test(sim_test
  SOURCES multiplexer_test.cpp
  LINKS swarm::sim
  LABELS sim)
