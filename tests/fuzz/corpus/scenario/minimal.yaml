arena: {width: 6, height: 4}
step_limit: 7
robots:
  - {start: [1, 1], goal: [5, 3]}
