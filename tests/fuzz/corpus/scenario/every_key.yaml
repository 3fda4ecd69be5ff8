# every key
name: full
description: every key of the schema
arena: {width: 20, height: 10}
time_step: 0.05
step_limit: 321
sensor:
  rays: 4
  angles_deg: [0, 90, 180, -90]
  max_range: 3.5
  noise_std: 0.01
  dropout: 0.05
robot_defaults:
  radius: 0.25
  goal_radius: 0.4
  max_speed: 0.6
  max_turn_rate: 1.5
  max_acceleration: 2.0
  max_angular_acceleration: 5.0
obstacles:
  - circle: {center: [5, 5], radius: 1}
  - polygon: [[8, 1], [10, 1], [10, 3], [9, 2], [8, 3]]
  - rectangle: {min: [12, 6], max: [14, 8]}
  - wall: [[16, 0], [16, 4]]
moving_obstacles:
  - {name: Loop, radius: 0.3, speed: 0.5, mode: loop, path: [[2, 8], [4, 8], [4, 9]]}
  - {radius: 0.2, speed: 0.25, mode: back_and_forth, path: [[18, 2], [18, 8]]}
  - {radius: 0.1, speed: 0, path: [[11, 9]]}
robots:
  - {name: A, start: [1, 1, 90], goal: [19, 9], jitter: {position: 0.1, heading_deg: 10}}
  - {start: [1, 3, 270], goal: [19, 7], radius: 0.3, max_speed: 0.8}
  - start: [1, 5]
    goal: [19, 5]
    goal_radius: 0.5
    max_turn_rate: 3
    max_acceleration: 1.5
    max_angular_acceleration: 4
    jitter: {position: 0.2}
  - {start: [3, 1, -180], goal: [19, 3], jitter: {heading_deg: 45}}
spawn:
  start_region: {min: [0.5, 6], max: [2.5, 9.5]}
  goal: [19, 1]
  heading_deg: 540
  radius: 0.15
  max_speed: 0.7
