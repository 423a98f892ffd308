version: 1
name: two doors far apart, a person standing in the near one for good
world: [0, 0, 60, 80]
margin: 0.3
enlarge: offset
robot: {start: [5, 20], goal: [55, 20], speed: 1.0, max_speed: 2.0, sensor_range: 10}
static_obstacles:
  - [[29.5, 0], [30.5, 0], [30.5, 19], [29.5, 19]]
  - [[29.5, 21], [30.5, 21], [30.5, 60], [29.5, 60]]
  - [[29.5, 62], [30.5, 62], [30.5, 80], [29.5, 80]]
dynamic_obstacles:
  - shape: [[-0.8, -0.8], [0.8, -0.8], [0.8, 0.8], [-0.8, 0.8]]
    start: [30, 20]
planner: {method: exact, dynamic: {timeout_s: 400}}
