# The paper's Fig. 8: several convex and concave obstacles in a narrow area;
# robots R1-R3 go to their own goals past pockets that are local minima for
# a goal-seeking controller.
name: concave_narrow
description: convex and concave obstacles in a narrow area; robots R1-R3 go to their goals (paper Fig. 8)
arena: {width: 12.0, height: 7.0}
time_step: 0.1
step_limit: 1500
sensor: {rays: 24, max_range: 2.0}
robot_defaults: {radius: 0.2, goal_radius: 0.3, max_speed: 0.5, max_turn_rate: 2.0}
obstacles:
  # A C open to the left (a pocket on R2's straight line).
  - polygon: [[3.0, 2.6], [4.6, 2.6], [4.6, 4.4], [3.0, 4.4], [3.0, 4.0], [4.2, 4.0], [4.2, 3.0], [3.0, 3.0]]
  # An L.
  - polygon: [[6.0, 0.0], [6.4, 0.0], [6.4, 1.8], [7.6, 1.8], [7.6, 2.2], [6.0, 2.2]]
  # A V (arrowhead) pointing right, its notch facing R1.
  - polygon: [[5.6, 4.6], [7.4, 5.4], [5.6, 6.2], [6.4, 5.4]]
  # Convex ones.
  - circle: {center: [8.6, 3.6], radius: 0.5}
  - polygon: [[9.4, 5.2], [10.4, 5.0], [10.2, 6.2]]
  - rectangle: {min: [8.8, 0.8], max: [9.4, 2.0]}
  - circle: {center: [5.4, 1.2], radius: 0.35}
robots:
  - {name: R1, start: [0.8, 5.4, 0], goal: [11.2, 5.8], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R2, start: [0.8, 3.5, 0], goal: [11.2, 3.5], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R3, start: [0.8, 1.4, 0], goal: [11.2, 1.0], jitter: {position: 0.1, heading_deg: 10}}
spawn:
  start_region: {min: [0.3, 0.4], max: [1.6, 6.6]}
  goal_region: {min: [10.8, 0.4], max: [11.6, 6.6]}
  heading_deg: 0
