# sim: the 2-D world, scenarios, benchmark environments (multiplexer, mazes),
# baselines and the plant side of HIL. Depends on core and drivers.
swarm_folder_library(sim
  SOURCES
    src/multiplexer.cpp
  PUBLIC_LINKS swarm::core swarm::drivers)
