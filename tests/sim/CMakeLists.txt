swarm_add_test(sim_test
  SOURCES maze_test.cpp multiplexer_test.cpp
  LINKS swarm::sim
  LABELS sim)
target_compile_definitions(sim_test PRIVATE SWARM_MAZES_DIR="${PROJECT_SOURCE_DIR}/sim/mazes")
