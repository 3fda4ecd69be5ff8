# core: the learning engine and robot decision logic. No I/O; depends on
# Eigen and the C++ standard library only (DESIGN.md, dependency rules).
swarm_folder_library(core
  SOURCES
    src/ternary_format.cpp
    src/xcs.cpp
    src/xcs_parameters.cpp
  PUBLIC_LINKS Eigen3::Eigen)
