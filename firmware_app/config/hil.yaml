# firmware_app configuration for hardware-in-the-loop: the robot's firmware
# against the simulated plant on a simulated CAN bus, lock-step on the
# plant's SYNC frames. Keys as in robot.yaml (the commented reference).

robot:
  id: 1
  goal: [4.0, 3.0]

can:
  port: sim:robot1?node=robot1   # the simulated bus the HIL plant joins

sensors:
  count: 8
  max_range_m: 4.0

dds:
  enabled: true
  domain: 0
  profiles_file: ../../transport/profiles/swarm_profiles.xml
  participant_profile: swarm.participant.loopback   # nothing leaves this machine

control:
  rate_hz: 100
  clock: sync              # one control step per SYNC frame from the plant
  sync_timeout_s: 2.0

learner:
  method: xcsgd
  seed: 1

persistence:
  population_file: robot-1.pop   # next to this file
  map_file: robot-1.swmap
  save_interval_s: 10

realtime:
  lock_memory: false
  fifo_priority: 0
  cpu: -1
