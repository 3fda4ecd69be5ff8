# Harder, for robot-robot avoidance: eight robots on a circle each go to the
# opposite point, so all paths cross in the middle, where an obstacle loops.
name: crossing_swap
description: eight robots swap to antipodal points through a centre crossed by a looping obstacle
arena: {width: 10.0, height: 10.0}
time_step: 0.1
step_limit: 1500
sensor: {rays: 24, max_range: 2.0}
robot_defaults: {radius: 0.2, goal_radius: 0.3, max_speed: 0.5, max_turn_rate: 2.0}
moving_obstacles:
  - {name: O1, radius: 0.35, speed: 0.3, mode: loop, path: [[4.2, 4.2], [5.8, 4.2], [5.8, 5.8], [4.2, 5.8]]}
robots:
  - {name: R1, start: [9.0, 5.0, 180], goal: [1.0, 5.0]}
  - {name: R2, start: [7.83, 7.83, -135], goal: [2.17, 2.17]}
  - {name: R3, start: [5.0, 9.0, -90], goal: [5.0, 1.0]}
  - {name: R4, start: [2.17, 7.83, -45], goal: [7.83, 2.17]}
  - {name: R5, start: [1.0, 5.0, 0], goal: [9.0, 5.0]}
  - {name: R6, start: [2.17, 2.17, 45], goal: [7.83, 7.83]}
  - {name: R7, start: [5.0, 1.0, 90], goal: [5.0, 9.0]}
  - {name: R8, start: [7.83, 2.17, 135], goal: [2.17, 7.83]}
