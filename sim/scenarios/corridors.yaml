# Harder, for wall following and dead ends: a corridor maze of walls and
# rectangles, with a patrolling obstacle in the main corridor and a dead end
# on the direct line to the goals.
name: corridors
description: corridor maze with a dead end on the direct line and a patrolling obstacle
arena: {width: 14.0, height: 10.0}
time_step: 0.1
step_limit: 3000
sensor: {rays: 24, max_range: 2.0}
robot_defaults: {radius: 0.2, goal_radius: 0.4, max_speed: 0.5, max_turn_rate: 2.0}
obstacles:
  - rectangle: {min: [3.0, 0.0], max: [3.4, 7.0]}
  - rectangle: {min: [6.5, 3.0], max: [6.9, 10.0]}
  - rectangle: {min: [10.0, 0.0], max: [10.4, 7.0]}
  - wall: [[6.9, 5.0], [9.0, 5.0]]
  - wall: [[3.4, 5.0], [5.2, 5.0]]
  - circle: {center: [8.3, 1.5], radius: 0.4}
moving_obstacles:
  - {name: O1, radius: 0.3, speed: 0.3, mode: back_and_forth, path: [[4.8, 1.0], [4.8, 8.8]]}
  - {name: O2, radius: 0.3, speed: 0.25, mode: back_and_forth, path: [[8.2, 3.0], [8.2, 9.0]]}
robots:
  - {name: R1, start: [1.0, 1.5, 90], goal: [12.5, 8.5], jitter: {position: 0.1, heading_deg: 15}}
  - {name: R2, start: [1.8, 1.5, 90], goal: [12.5, 7.5], jitter: {position: 0.1, heading_deg: 15}}
  - {name: R3, start: [1.4, 2.5, 90], goal: [12.5, 6.5], jitter: {position: 0.1, heading_deg: 15}}
spawn:
  start_region: {min: [0.4, 0.4], max: [2.6, 9.6]}
  goal_region: {min: [11.0, 5.0], max: [13.6, 9.6]}
