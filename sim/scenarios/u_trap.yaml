# The paper's Fig. 6: a U-shaped trap between four robots and their goal G.
# The trap opens towards the robots, so the straight line to G leads into
# it; three obstacles move up and down inside the U.
name: u_trap
description: U-shaped trap with three obstacles moving up and down inside; four robots go to G beyond it (paper Fig. 6)
arena: {width: 12.0, height: 8.0}
time_step: 0.1
step_limit: 1500
sensor: {rays: 24, max_range: 2.0}
robot_defaults:
  radius: 0.2
  goal_radius: 1.0
  max_speed: 0.5
  max_turn_rate: 2.0
  max_acceleration: 1.0
  max_angular_acceleration: 6.0
obstacles:
  # The U: a concave polygon, open to the left (x = 4.5), closed at x = 7.6.
  - polygon: [[4.5, 1.6], [7.6, 1.6], [7.6, 6.4], [4.5, 6.4], [4.5, 6.0], [7.2, 6.0],
              [7.2, 2.0], [4.5, 2.0]]
moving_obstacles:
  - {name: O1, radius: 0.25, speed: 0.25, mode: back_and_forth, path: [[5.3, 2.5], [5.3, 5.5]]}
  - {name: O2, radius: 0.25, speed: 0.35, mode: back_and_forth, path: [[6.0, 5.5], [6.0, 2.5]]}
  - {name: O3, radius: 0.25, speed: 0.30, mode: back_and_forth, path: [[6.7, 2.5], [6.7, 5.5]]}
robots:
  - {name: R1, start: [1.2, 3.1, 0], goal: [10.5, 4.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R2, start: [1.2, 3.7, 0], goal: [10.5, 4.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R3, start: [1.2, 4.3, 0], goal: [10.5, 4.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R4, start: [1.2, 4.9, 0], goal: [10.5, 4.0], jitter: {position: 0.1, heading_deg: 10}}
spawn:
  start_region: {min: [0.4, 0.4], max: [3.0, 7.6]}
  goal_region: {min: [9.5, 1.0], max: [11.5, 7.0]}
  heading_deg: 0
