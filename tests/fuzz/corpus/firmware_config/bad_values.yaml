robot:
  id: 70000
  goal: [.nan, 2]
can:
  port: vcan:can0
  heartbeat_node: 128
sensors:
  count: 4
  angles_deg: [0, 90, 200]
learner:
  population_size: 4097
  beta: 1.5
realtime:
  fifo_priority: 100
  cpu: -2
