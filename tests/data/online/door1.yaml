version: 1
name: one door, a person standing in it for 20 s
world: [0, 0, 20, 10]
margin: 0.3
enlarge: offset
robot: {start: [2, 5], goal: [18, 5], speed: 1.0, max_speed: 2.0, sensor_range: 10}
static_obstacles:
  - [[9.5, 0], [10.5, 0], [10.5, 4], [9.5, 4]]
  - [[9.5, 6], [10.5, 6], [10.5, 10], [9.5, 10]]
dynamic_obstacles:
  - shape: [[-0.8, -0.8], [0.8, -0.8], [0.8, 0.8], [-0.8, 0.8]]
    start: [10, 5]
    legs:
      - {velocity: [0, 0], duration: 20}
      - {velocity: [1, 0], duration: 3}
      - {velocity: [0, 1], duration: 3.5}
planner: {method: exact, dynamic: {timeout_s: 120}}
