swarm_add_test(core_foundation_test
  SOURCES random_test.cpp ternary_test.cpp
  LINKS swarm::core
  LABELS core)

swarm_add_test(core_strength_lcs_test
  SOURCES strength_lcs_test.cpp
  LINKS swarm::core swarm::sim
  LABELS core)
swarm_add_test(core_xcs_test
  SOURCES xcs_operators_test.cpp xcs_learning_test.cpp
  LINKS swarm::core swarm::sim
  LABELS core)
# Own executable: it links the counting operator new/delete of tests/support.
swarm_add_test(core_allocation_test
  SOURCES xcs_allocation_test.cpp
  LINKS swarm::core swarm::sim swarm::test_allocation_counter
  LABELS core)
target_compile_definitions(core_allocation_test PRIVATE SWARM_MAZES_DIR="${PROJECT_SOURCE_DIR}/sim/mazes")
swarm_add_test(core_exchange_test
  SOURCES population_codec_test.cpp shared_rule_test.cpp
  LINKS swarm::core swarm::sim
  LABELS core)
swarm_add_test(core_swarm_fitness_test
  SOURCES swarm_fitness_test.cpp
  LINKS swarm::core
  LABELS core)
swarm_add_test(core_navigation_test
  SOURCES navigation_encoding_test.cpp
  LINKS swarm::core swarm::test_allocation_counter
  LABELS core)
swarm_add_test(core_rule_sharing_test
  SOURCES rule_sharing_test.cpp
  LINKS swarm::core
  LABELS core)
swarm_add_test(core_tabular_q_test
  SOURCES tabular_q_test.cpp
  LINKS swarm::core swarm::test_allocation_counter
  LABELS core)
swarm_add_test(core_guidance_map_test
  SOURCES guidance_map_test.cpp
  LINKS swarm::core
  LABELS core)
swarm_add_test(core_scan_motion_test
  SOURCES scan_motion_test.cpp
  LINKS swarm::core
  LABELS core)
swarm_add_test(core_robot_controller_test
  SOURCES robot_controller_test.cpp
  LINKS swarm::core swarm::test_allocation_counter
  LABELS core)
swarm_add_test(core_mover_tracker_test
  SOURCES mover_tracker_test.cpp
  LINKS swarm::core
  LABELS core)
swarm_add_test(core_crossing_gate_test
  SOURCES crossing_gate_test.cpp
  LINKS swarm::core swarm::test_allocation_counter
  LABELS core)
