find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# sim: the 2-D world, scenarios, benchmark environments (multiplexer, mazes),
# baselines and the plant side of HIL. Depends on core and drivers.
swarm_folder_library(sim
  SOURCES
    src/geometry.cpp
    src/scene_index.cpp
    src/kinematics.cpp
    src/waypoint_path.cpp
    src/world.cpp
    src/baselines.cpp
    src/scenario.cpp
    src/episode_runner.cpp
    src/controller_catalogue.cpp
    src/learning_controllers.cpp
    src/path_planner.cpp
    src/maze.cpp
    src/multiplexer.cpp
    src/hil/hil_swarm.cpp
    src/hil/firmware_fleet.cpp
    src/hil/fault_plan.cpp
    src/hil/network_topology.cpp
  PUBLIC_LINKS swarm::core swarm::drivers
  PRIVATE_LINKS swarm::yaml_cpp nlohmann_json::nlohmann_json)

# xcs_bench: the core's benchmark program (multiplexer; mazes follow).
add_executable(xcs_bench tools/xcs_bench.cpp)
target_link_libraries(xcs_bench PRIVATE swarm::sim CLI11::CLI11 nlohmann_json::nlohmann_json swarm::warnings)

# swarm_sim: the simulator program (run, experiment, bench; hil in its own
# file, the two share swarm_sim_commands.hpp). The target is swarm_sim_cli
# because swarm_sim is the folder's library.
add_executable(swarm_sim_cli tools/swarm_sim.cpp tools/swarm_sim_hil.cpp)
set_target_properties(swarm_sim_cli PROPERTIES OUTPUT_NAME swarm_sim)
target_compile_definitions(swarm_sim_cli PRIVATE
  SWARM_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/tools/plot_run.py")
target_link_libraries(swarm_sim_cli PRIVATE swarm::sim CLI11::CLI11 nlohmann_json::nlohmann_json
                                            Threads::Threads swarm::warnings)
# swarm_sim hil starts firmware_app: the top-level CMakeLists.txt gives it
# the path of the one this build makes (a run-time path only; sim includes
# nothing of firmware_app).

# The hardware-in-the-loop side of sim that uses transport (DESIGN.md:
# sim/hil -> transport): the swarm channel over Fast DDS (--transport dds).
if(SWARM_WITH_DDS)
  add_library(swarm_sim_hil STATIC src/hil/dds_swarm_channel.cpp src/hil/swarm_monitor.cpp)
  add_library(swarm::sim_hil ALIAS swarm_sim_hil)
  target_link_libraries(swarm_sim_hil PUBLIC swarm::sim swarm::transport PRIVATE swarm::warnings)
  set_target_properties(swarm_sim_hil PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(swarm_sim_cli PRIVATE swarm::sim_hil)
  target_compile_definitions(swarm_sim_cli PRIVATE
    SWARM_SIM_WITH_DDS=1
    SWARM_DDS_PROFILES_FILE="${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml")
endif()

# swarm_pop: dump a saved population as JSON lines, or check it against the
# bounds a received rule must meet.
add_executable(swarm_pop tools/swarm_pop.cpp)
target_link_libraries(swarm_pop PRIVATE swarm::sim CLI11::CLI11 nlohmann_json::nlohmann_json swarm::warnings)
