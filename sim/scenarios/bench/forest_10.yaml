# Benchmark forest: 10 static obstacles in a 50 m arena
# (sim/tools/make_forest_scenario.py --obstacles 10 --size 50 --seed 1).
name: forest_10
description: benchmark, 10 random static obstacles, robots spawned anywhere
arena: {width: 50, height: 50}
time_step: 0.1
step_limit: 2000
sensor: {rays: 8, max_range: 2.0}
obstacles:
  - polygon: [[41.543, 37.748], [41.393, 37.468], [41.711, 37.478]]
  - polygon: [[22.669, 31.928], [22.876, 32.174], [22.706, 32.447], [22.394, 32.370], [22.371, 32.049]]
  - circle: {center: [2.524, 41.000], radius: 0.173}
  - polygon: [[37.211, 1.445], [37.500, 1.104], [37.651, 1.525]]
  - polygon: [[12.429, 45.887], [12.425, 46.275], [12.055, 46.392], [11.829, 46.076], [12.061, 45.764]]
  - circle: {center: [2.371, 26.975], radius: 0.158}
  - polygon: [[19.050, 11.796], [19.402, 11.230], [19.716, 11.819]]
  - polygon: [[11.572, 22.042], [11.676, 21.890], [11.853, 21.942], [11.858, 22.127], [11.684, 22.189]]
  - circle: {center: [12.194, 11.619], radius: 0.208}
  - polygon: [[15.159, 2.059], [15.147, 2.518], [14.756, 2.278]]
robots:
  - {name: R1, start: [0.5, 0.5, 45], goal: [49.0, 49.0]}
spawn:
  start_region: {min: [0.4, 0.4], max: [49.6, 49.6]}
  goal_region: {min: [0.5, 0.5], max: [49.5, 49.5]}
