# Checks on the sources themselves (run on the host, also in cross builds).
add_test(NAME dependency_rules
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rules.cmake)
# The checker itself must catch a violating tree.
add_test(NAME dependency_rules_detect_violations
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/violating_tree
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rules.cmake)
set_tests_properties(dependency_rules_detect_violations PROPERTIES
  PASS_REGULAR_EXPRESSION "core may not include <unistd.h>.*drivers may not include swarm/transport/")
set_tests_properties(dependency_rules dependency_rules_detect_violations PROPERTIES LABELS tools)

find_program(CLANG_FORMAT_EXECUTABLE clang-format)
if(CLANG_FORMAT_EXECUTABLE)
  add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
  set_tests_properties(clang_format PROPERTIES LABELS tools)
endif()
