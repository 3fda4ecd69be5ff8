arena:
  width: 8
  height: 8
step_limit: 100
obstacles:
  - polygon:
      - [2, 2]
      - [4, 2]
      - [4, 4]
      - [3, 3]
      - [2, 4]
  - rectangle:
      min: [5, 5]
      max: [6, 7]
robots:
  - name: only
    start: [1, 1, -90]
    goal: [7, 7]
