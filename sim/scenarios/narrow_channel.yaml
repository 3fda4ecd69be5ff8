# The paper's Fig. 7: robots pass a narrow channel in which three obstacles
# move along straight lines (across the channel and along it).
name: narrow_channel
description: narrow channel with three obstacles moving along straight lines; three robots pass it (paper Fig. 7)
arena: {width: 14.0, height: 6.0}
time_step: 0.1
step_limit: 1500
sensor: {rays: 24, max_range: 2.0}
robot_defaults: {radius: 0.2, goal_radius: 0.3, max_speed: 0.5, max_turn_rate: 2.0}
obstacles:
  # The channel: 1.6 m wide (y 2.2 to 3.8) from x = 3.5 to x = 10.5, with a
  # funnel on each side.
  - polygon: [[3.5, 0.0], [10.5, 0.0], [10.5, 2.2], [3.5, 2.2], [2.5, 0.0]]
  - polygon: [[2.5, 6.0], [3.5, 3.8], [10.5, 3.8], [10.5, 6.0]]
  - polygon: [[10.5, 2.2], [10.5, 0.0], [11.5, 0.0]]
  - polygon: [[10.5, 3.8], [11.5, 6.0], [10.5, 6.0]]
moving_obstacles:
  - {name: O1, radius: 0.25, speed: 0.2, mode: back_and_forth, path: [[5.0, 2.5], [5.0, 3.5]]}
  - {name: O2, radius: 0.25, speed: 0.3, mode: back_and_forth, path: [[6.5, 3.3], [8.5, 3.3]]}
  - {name: O3, radius: 0.25, speed: 0.2, mode: back_and_forth, path: [[9.5, 3.5], [9.5, 2.5]]}
robots:
  - {name: R1, start: [0.8, 2.0, 0], goal: [13.2, 4.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R2, start: [0.8, 3.0, 0], goal: [13.2, 3.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R3, start: [0.8, 4.0, 0], goal: [13.2, 2.0], jitter: {position: 0.1, heading_deg: 10}}
spawn:
  start_region: {min: [0.3, 0.8], max: [1.8, 5.2]}
  goal_region: {min: [12.4, 0.8], max: [13.6, 5.2]}
  heading_deg: 0
