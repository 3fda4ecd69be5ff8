# GoogleTest suites, one folder per product folder. Labels: the folder name,
# plus "dds" for tests that start DDS participants, "slow" for long runs and
# "multiprocess" for tests that start several processes or namespaces.
# "host-only" marks tests that cannot run under qemu-user in the cross presets:
# Fast DDS discovery does not complete there (measured on aarch64: no
# participant ever matches; see README, "Cross builds").
# The fast suite: ctest -LE 'slow|multiprocess'.
find_package(GTest REQUIRED)
include(GoogleTest)

# Environment of tests that run Fast DDS under the sanitizers: Debian's
# libfastrtps 2.9 frees some objects with a sized delete of a base type
# (RTPSWriter), which AddressSanitizer reports as new-delete-type-mismatch
# from inside the library; the ROS 2 CI sets the same option for it.
set(SWARM_DDS_TEST_ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0")

# swarm_add_test(<name> SOURCES ... LINKS ... LABELS ... [ENVIRONMENT VAR=VALUE] [TIMEOUT S])
function(swarm_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT;ENVIRONMENT" "SOURCES;LINKS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} GTest::gmock GTest::gtest_main swarm::warnings)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # PRE_TEST: list the tests when ctest runs, so that building never runs a
  # test binary (cross builds list them through the emulator).
  # gtest_discover_tests (CMake 3.25) cannot carry a list in PROPERTIES, so
  # the labels are joined into one, "idl:dds": ctest -L/-LE take regular
  # expressions, so `ctest -L dds` and `ctest -LE slow` still select by part.
  string(REPLACE ";" ":" labels "${ARG_LABELS}")
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${labels}" TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "${ARG_ENVIRONMENT}")
endfunction()

# Counting operator new/delete for allocation-free tests (tests/support).
add_library(swarm_test_allocation_counter OBJECT support/allocation_counter.cpp)
add_library(swarm::test_allocation_counter ALIAS swarm_test_allocation_counter)
target_include_directories(swarm_test_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(swarm_test_allocation_counter PRIVATE swarm::warnings)

add_subdirectory(core)
add_subdirectory(drivers)
if(SWARM_WITH_DDS)
  add_subdirectory(idl)
  add_subdirectory(transport)
endif()
add_subdirectory(sim)
add_subdirectory(firmware_app)
if(SWARM_WITH_DDS)
  add_subdirectory(hil)
endif()
add_subdirectory(tools)
