name: t
arena: {width: 10, height: 8}
step_limit: 100
step_limt: 5
robots:
  - {start: [1, 1, 0], goal: [9, 7]}
