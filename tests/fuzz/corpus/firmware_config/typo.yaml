robot:
  id: 1
  goal: [1, 2]
dds:
  enabled: false
control:
  rate_hz: 100
  rate_hz: 200
  clok: sync
