# yaml-cpp as the imported target swarm::yaml_cpp, for host and cross builds.
#
# Debian 12's libyaml-cpp-dev is not Multi-Arch: same, so a cross build
# cannot have the arm64/armhf -dev package beside the host's. Its headers are
# architecture independent, so a cross build takes the host's headers from
# /usr/include and links the target's runtime library (libyaml-cpp0.7:<arch>,
# installed by scripts/setup-debian.sh) by its soname.
if(TARGET swarm::yaml_cpp)
  return()
endif()

if(NOT CMAKE_CROSSCOMPILING)
  find_package(yaml-cpp 0.7 REQUIRED CONFIG)
  add_library(swarm::yaml_cpp INTERFACE IMPORTED)
  target_link_libraries(swarm::yaml_cpp INTERFACE yaml-cpp)
  return()
endif()

find_path(SWARM_YAML_CPP_INCLUDE_DIR yaml-cpp/yaml.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH)
find_library(SWARM_YAML_CPP_LIBRARY
  NAMES libyaml-cpp.so.0.7 yaml-cpp
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
  NO_DEFAULT_PATH)
if(NOT SWARM_YAML_CPP_INCLUDE_DIR OR NOT SWARM_YAML_CPP_LIBRARY)
  message(FATAL_ERROR
    "yaml-cpp for ${CMAKE_LIBRARY_ARCHITECTURE} not found (headers: ${SWARM_YAML_CPP_INCLUDE_DIR}, "
    "library: ${SWARM_YAML_CPP_LIBRARY}); run scripts/setup-debian.sh")
endif()
add_library(swarm::yaml_cpp UNKNOWN IMPORTED)
set_target_properties(swarm::yaml_cpp PROPERTIES
  IMPORTED_LOCATION "${SWARM_YAML_CPP_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${SWARM_YAML_CPP_INCLUDE_DIR}")
message(STATUS "swarm: yaml-cpp for ${CMAKE_LIBRARY_ARCHITECTURE}: ${SWARM_YAML_CPP_LIBRARY}")
