cmake_minimum_required(VERSION 3.25)
project(swarm_xcs VERSION 0.1.0 DESCRIPTION "XCS-GD swarm robot controller" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(SWARM_WERROR "Treat compiler warnings as errors" OFF)
option(SWARM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SWARM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SWARM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SWARM_WITH_DDS "Build idl/ and transport/ (needs Fast DDS for the target)" ON)
option(SWARM_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

include(SwarmCompileOptions)
if(SWARM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SWARM_BUILD_FUZZERS needs clang (libFuzzer); use the `fuzz` preset")
  endif()
  # Coverage instrumentation in every library the fuzz targets link, so that
  # libFuzzer sees the parsers' branches (the targets add -fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Third-party packages (Debian 12; scripts/setup-debian.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
include(SwarmYamlCpp)
if(SWARM_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  include(SwarmFastddsgen)
endif()

# One target per folder. What each target links is the dependency rule of
# DESIGN.md: a folder can only include the public headers of the targets it
# links, and tests/tools/dependency_rules.cmake checks the sources too.
add_subdirectory(core)
add_subdirectory(drivers)
if(SWARM_WITH_DDS)
  add_subdirectory(idl)
  add_subdirectory(transport)
endif()
add_subdirectory(sim)
add_subdirectory(firmware_app)
# swarm_sim hil starts the firmware_app of this build (unless --firmware
# says otherwise): a path at run time, not a link.
target_compile_definitions(swarm_sim_cli PRIVATE SWARM_FIRMWARE_APP_PATH="$<TARGET_FILE:firmware_app>")
add_dependencies(swarm_sim_cli firmware_app)

if(SWARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SWARM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(SWARM_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

message(STATUS "swarm: DDS=${SWARM_WITH_DDS} tests=${SWARM_BUILD_TESTS} "
               "benchmarks=${SWARM_BUILD_BENCHMARKS} sanitizers=${SWARM_SANITIZE} werror=${SWARM_WERROR}")
