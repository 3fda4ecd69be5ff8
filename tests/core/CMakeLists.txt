swarm_add_test(core_foundation_test
  SOURCES random_test.cpp ternary_test.cpp
  LINKS swarm::core
  LABELS core)
