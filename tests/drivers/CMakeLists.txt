swarm_add_test(drivers_test
  SOURCES range_frame_test.cpp
  LINKS swarm::drivers
  LABELS drivers)
