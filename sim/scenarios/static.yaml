# The paper's Fig. 1: swarm robots in a rectangular area with static
# obstacles (circles and polygons), each robot going to its own goal.
name: static
description: static environment, three robots cross an area of circular and polygonal obstacles (paper Fig. 1)
arena: {width: 10.0, height: 10.0}
time_step: 0.1
step_limit: 1200
sensor: {rays: 24, max_range: 2.0}
robot_defaults: {radius: 0.2, goal_radius: 0.3, max_speed: 0.5, max_turn_rate: 2.0}
obstacles:
  - circle: {center: [3.0, 3.2], radius: 0.6}
  - circle: {center: [6.8, 6.6], radius: 0.7}
  - circle: {center: [2.6, 7.2], radius: 0.5}
  - polygon: [[4.6, 4.4], [5.8, 4.0], [6.2, 5.2], [5.0, 5.8]]
  - polygon: [[7.0, 2.0], [8.4, 2.4], [7.6, 3.6]]
  - rectangle: {min: [4.2, 7.6], max: [5.6, 8.2]}
  - rectangle: {min: [1.0, 4.8], max: [1.6, 5.8]}
robots:
  - {name: R1, start: [0.8, 0.8, 45], goal: [9.0, 9.0], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R2, start: [0.8, 2.2, 30], goal: [9.2, 7.6], jitter: {position: 0.1, heading_deg: 10}}
  - {name: R3, start: [2.2, 0.8, 60], goal: [7.8, 9.2], jitter: {position: 0.1, heading_deg: 10}}
spawn:
  start_region: {min: [0.4, 0.4], max: [2.4, 2.4]}
  goal_region: {min: [7.8, 7.8], max: [9.6, 9.6]}
