swarm_add_test(transport_test
  SOURCES rule_validation_test.cpp sample_validation_test.cpp realtime_queue_test.cpp
  LINKS swarm::transport
  LABELS transport)

# SwarmNode over Fast DDS in one process (loopback-only profile).
swarm_add_test(swarm_node_test
  SOURCES swarm_node_test.cpp
  LINKS swarm::transport swarm::test_allocation_counter
  LABELS "transport;dds;host-only"
  ENVIRONMENT ${SWARM_DDS_TEST_ENVIRONMENT}
  TIMEOUT 120)
target_compile_definitions(swarm_node_test PRIVATE
  SWARM_PROFILES_FILE="${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml")

# DDS Security in one process: security files, OpenSSL's verdicts on
# identities from scripts/make-swarm-security.sh, two secure robots, refusals,
# a revoked robot shut out. Its participants refuse handshakes (a revoked
# certificate): security_test.cpp suppresses Fast DDS's leak there itself
# (the sanitizer hooks; tests/support/lsan_fastdds_security.supp says what).
swarm_add_test(transport_security_test
  SOURCES security_test.cpp
  LINKS swarm::transport swarm::test_allocation_counter
  LABELS "transport;dds;security;host-only"
  ENVIRONMENT ${SWARM_DDS_TEST_ENVIRONMENT}
  TIMEOUT 120)
target_compile_definitions(transport_security_test PRIVATE
  SWARM_PROFILES_FILE="${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml"
  SWARM_MAKE_SWARM_SECURITY="${PROJECT_SOURCE_DIR}/scripts/make-swarm-security.sh")

# A stand-in robot process (one SwarmNode) for the multi-process tests and
# the transport benchmark.
add_executable(swarm_test_robot swarm_test_robot.cpp)
target_link_libraries(swarm_test_robot PRIVATE swarm::transport swarm::warnings)

# Robot processes: rule exchange between four, a late joiner, SIGKILL and
# membership, a discovery server.
swarm_add_test(swarm_processes_test
  SOURCES swarm_processes_test.cpp
  LINKS swarm::transport
  LABELS "transport;dds;multiprocess;host-only"
  ENVIRONMENT ${SWARM_DDS_TEST_ENVIRONMENT}
  TIMEOUT 120)
add_dependencies(swarm_processes_test swarm_test_robot)
target_compile_definitions(swarm_processes_test PRIVATE
  SWARM_TEST_ROBOT="$<TARGET_FILE:swarm_test_robot>"
  SWARM_PROFILES_FILE="${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml")

# swarm_dds end to end: echo and members against swarm_test_robot processes,
# partitions, a robot joining and leaving, bad usage exit 2, timeout exit 1.
add_test(NAME swarm_dds_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/swarm_dds_cli_test.sh $<TARGET_FILE:swarm_dds>
                 $<TARGET_FILE:swarm_test_robot>
                 ${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml)
set_tests_properties(swarm_dds_cli PROPERTIES LABELS "transport:dds:multiprocess:host-only"
                     TIMEOUT 120 ENVIRONMENT "${SWARM_DDS_TEST_ENVIRONMENT}")

# swarm_dds rogue: hostile samples of every kind and a flood against two
# swarm_test_robot processes; they survive, reject them and take in no
# hostile rule; bad usage exit 2.
add_test(NAME swarm_dds_rogue
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/swarm_dds_rogue_test.sh $<TARGET_FILE:swarm_dds>
                 $<TARGET_FILE:swarm_test_robot>
                 ${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml)
set_tests_properties(swarm_dds_rogue PROPERTIES LABELS "transport:dds:multiprocess:host-only"
                     TIMEOUT 120 ENVIRONMENT "${SWARM_DDS_TEST_ENVIRONMENT}")

# DDS Security (issue #10): identities from scripts/make-swarm-security.sh;
# refusals (expired, another swarm's permissions, wrong domain, wrong key,
# another authority's certificate), a valid exchange with a tshark capture
# of this namespace's loopback that must hold no payload, attackers without
# an identity or with another authority's that read and deliver nothing, and
# the same exchange in the clear as the capture's control. Skipped (77)
# outside a private network namespace.
add_test(NAME swarm_security
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/swarm_security_test.sh $<TARGET_FILE:swarm_dds>
                 $<TARGET_FILE:swarm_test_robot>
                 ${PROJECT_SOURCE_DIR}/transport/profiles/swarm_profiles.xml
                 ${PROJECT_SOURCE_DIR}/scripts/make-swarm-security.sh)
# Fast DDS 2.9's authentication plugin leaks when it refuses a participant
# of another authority (tests/support/lsan_fastdds_security.supp says what).
set_tests_properties(swarm_security PROPERTIES
                     LABELS "transport:dds:security:multiprocess:netns:host-only"
                     TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0:fast_unwind_on_malloc=0;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/support/lsan_fastdds_security.supp")
