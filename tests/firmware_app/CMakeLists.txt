swarm_add_test(firmware_app_test
  SOURCES command_line_test.cpp
  LINKS swarm::firmware
  LABELS firmware_app)
# Loop timing: histogram, absolute-deadline wake-up (sleeps about 0.3 s in
# all), real-time set-up and its fall-backs (forks an unprivileged child).
swarm_add_test(firmware_app_timing_test
  SOURCES loop_timing_test.cpp
  LINKS swarm::firmware swarm::test_allocation_counter Threads::Threads
  LABELS firmware_app)
