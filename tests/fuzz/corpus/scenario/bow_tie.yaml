arena: {width: 10, height: 8}
step_limit: 1
obstacles:
  - polygon: [[4, 4], [7, 7], [7, 4], [4, 6]]
robots:
  - {start: [1, 1], goal: [9, 7]}
