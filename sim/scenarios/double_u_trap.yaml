# Harder than Fig. 6: a U inside a bigger U, both open towards the robots,
# with obstacles moving up and down in each; the way to G is around both.
name: double_u_trap
description: nested U-shaped traps with moving obstacles in each; four robots go to G beyond them
arena: {width: 16.0, height: 10.0}
time_step: 0.1
step_limit: 2500
sensor: {rays: 24, max_range: 2.0}
robot_defaults: {radius: 0.2, goal_radius: 1.0, max_speed: 0.5, max_turn_rate: 2.0}
obstacles:
  - polygon: [[5.0, 1.5], [10.5, 1.5], [10.5, 8.5], [5.0, 8.5], [5.0, 8.1], [10.1, 8.1],
              [10.1, 1.9], [5.0, 1.9]]
  - polygon: [[6.8, 3.4], [9.0, 3.4], [9.0, 6.6], [6.8, 6.6], [6.8, 6.2], [8.6, 6.2],
              [8.6, 3.8], [6.8, 3.8]]
moving_obstacles:
  - {name: O1, radius: 0.25, speed: 0.3, mode: back_and_forth, path: [[6.0, 2.4], [6.0, 7.6]]}
  - {name: O2, radius: 0.25, speed: 0.25, mode: back_and_forth, path: [[7.8, 4.3], [7.8, 5.7]]}
  - {name: O3, radius: 0.25, speed: 0.35, mode: back_and_forth, path: [[9.6, 7.6], [9.6, 2.4]]}
robots:
  - {name: R1, start: [1.2, 4.1, 0], goal: [14.0, 5.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R2, start: [1.2, 4.7, 0], goal: [14.0, 5.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R3, start: [1.2, 5.3, 0], goal: [14.0, 5.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R4, start: [1.2, 5.9, 0], goal: [14.0, 5.0], jitter: {position: 0.1, heading_deg: 10}}
spawn:
  start_region: {min: [0.4, 0.4], max: [3.5, 9.6]}
  goal_region: {min: [12.5, 1.0], max: [15.5, 9.0]}
  heading_deg: 0
