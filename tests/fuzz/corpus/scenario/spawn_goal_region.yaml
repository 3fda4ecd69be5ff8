name: spawn
arena: {width: 6, height: 4}
step_limit: 50
sensor: {rays: 3, angles_deg: [-45, 0, 45], max_range: 0.5}
obstacles:
  - wall: [[3, 0], [3, 2]]
moving_obstacles:
  - {radius: 0.2, speed: 0.1, mode: loop, path: [[4, 1], [5, 1], [5, 3]]}
robots:
  - {start: [1, 1, 30], goal: [5, 3], jitter: {position: 0.3, heading_deg: 180}}
spawn:
  start_region: {min: [0.5, 0.5], max: [2, 3.5]}
  goal_region: {min: [4, 0.5], max: [5.5, 3.5]}
  radius: 0.1
