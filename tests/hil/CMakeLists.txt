# Hardware in the loop end to end: swarm_sim hil with real firmware_app
# processes on simulated CAN buses, sharing over Fast DDS (host only: DDS
# discovery does not work under qemu-user). Run inside a private network
# namespace (scripts/in-private-netns.sh, as the test suite does).
add_test(NAME hil_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_cli_test.sh $<TARGET_FILE:swarm_sim_cli>
                 $<TARGET_FILE:firmware_app> ${PROJECT_SOURCE_DIR}/sim/scenarios)
set_tests_properties(hil_cli PROPERTIES LABELS "hil:dds:multiprocess:host-only" TIMEOUT 300
                     ENVIRONMENT "${SWARM_DDS_TEST_ENVIRONMENT}")

# swarm_sim hil --security: the firmware and the plant's monitor with
# identities from scripts/make-swarm-security.sh; refused folders. Run
# alone: beside hil_fault_kill on a 2-core CI machine the plant's monitor
# once heard nothing of one of the three robots (session 23).
add_test(NAME hil_security
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_security_test.sh $<TARGET_FILE:swarm_sim_cli>
                 $<TARGET_FILE:firmware_app> ${PROJECT_SOURCE_DIR}/sim/scenarios
                 ${PROJECT_SOURCE_DIR}/scripts/make-swarm-security.sh)
set_tests_properties(hil_security PROPERTIES LABELS "hil:dds:security:multiprocess:host-only"
                     TIMEOUT 300 RUN_SERIAL TRUE ENVIRONMENT "${SWARM_DDS_TEST_ENVIRONMENT}")

# The fault tests (hil_faults_test.sh says what each checks); one test per
# fault so that a failure names it.
foreach(fault kill bus link cleanup rogue)
  add_test(NAME hil_fault_${fault}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_faults_test.sh $<TARGET_FILE:swarm_sim_cli>
                   $<TARGET_FILE:firmware_app> ${PROJECT_SOURCE_DIR}/sim/scenarios
                   $<TARGET_FILE:swarm_dds> $<TARGET_FILE:swarm_pop> ${fault})
  set_tests_properties(hil_fault_${fault} PROPERTIES LABELS "hil:faults:dds:multiprocess:netns:host-only"
                       TIMEOUT 300 ENVIRONMENT "${SWARM_DDS_TEST_ENVIRONMENT}")
endforeach()
