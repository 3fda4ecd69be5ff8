swarm_add_test(sim_test
  SOURCES geometry_test.cpp scene_index_test.cpp kinematics_test.cpp waypoint_path_test.cpp world_test.cpp
          baselines_test.cpp path_planner_test.cpp
          maze_test.cpp multiplexer_test.cpp
          scenario_test.cpp determinism_test.cpp
  LINKS swarm::sim
  LABELS sim)
target_compile_definitions(sim_test PRIVATE SWARM_MAZES_DIR="${PROJECT_SOURCE_DIR}/sim/mazes"
                                            SWARM_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/sim/scenarios")

add_test(NAME xcs_bench_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/xcs_bench_cli_test.sh $<TARGET_FILE:xcs_bench>
                 ${PROJECT_SOURCE_DIR}/sim/mazes)
set_tests_properties(xcs_bench_cli PROPERTIES LABELS "sim:host-only" TIMEOUT 120)

swarm_add_test(sim_allocation_test
  SOURCES sim_allocation_test.cpp
  LINKS swarm::sim swarm::test_allocation_counter
  LABELS sim)

# swarm_sim end to end: outputs, same seed byte-identical traces (also across
# --jobs), bench line, bad input exit 2; --plot needs the host's matplotlib.
add_test(NAME swarm_sim_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/swarm_sim_cli_test.sh $<TARGET_FILE:swarm_sim_cli>
                 ${PROJECT_SOURCE_DIR}/sim/scenarios)
set_tests_properties(swarm_sim_cli PROPERTIES LABELS "sim:dds:host-only" TIMEOUT 300
                     ENVIRONMENT "${SWARM_DDS_TEST_ENVIRONMENT}")

# The HIL plant's CAN side against stand-in firmware threads on simulated buses.
swarm_add_test(hil_swarm_test
  SOURCES hil_swarm_test.cpp
  LINKS swarm::sim Threads::Threads swarm::test_allocation_counter
  LABELS sim:hil)

# Multi-host HIL network: namespaces, bridge and veth pairs (needs root and
# iproute2's ip; skips otherwise). The test binary is its own UDP helper,
# re-run inside the namespaces.
swarm_add_test(network_topology_test
  SOURCES network_topology_test.cpp
  LINKS swarm::sim
  LABELS sim netns multiprocess host-only
  TIMEOUT 120)

# swarm_pop end to end on a population swarm_sim saved: dump lines and
# summary agree, check passes it and fails a hostile or out-of-bounds
# classifier (exit 1), corrupt or unreadable files and bad usage exit 2.
add_test(NAME swarm_pop_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/swarm_pop_cli_test.sh $<TARGET_FILE:swarm_pop>
                 $<TARGET_FILE:swarm_sim_cli> ${PROJECT_SOURCE_DIR}/sim/scenarios)
set_tests_properties(swarm_pop_cli PROPERTIES LABELS "sim:host-only" TIMEOUT 120)
