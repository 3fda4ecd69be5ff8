robot:
  id: 2
  goal:
    - 1.5
    - -2
sensors:
  count: 3
  angles_deg:
    - 0
    - 120
    - -120
dds:
  enabled: false
safety:
  max_speed_mps: 7
