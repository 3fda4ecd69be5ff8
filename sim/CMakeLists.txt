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
    src/maze.cpp
    src/multiplexer.cpp
  PUBLIC_LINKS swarm::core swarm::drivers)

find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# xcs_bench: the core's benchmark program (multiplexer; mazes follow).
add_executable(xcs_bench tools/xcs_bench.cpp)
target_link_libraries(xcs_bench PRIVATE swarm::sim CLI11::CLI11 nlohmann_json::nlohmann_json swarm::warnings)
