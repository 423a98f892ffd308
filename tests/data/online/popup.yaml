version: 1
name: a person appears where the robot is, then walks away
world: [0, 0, 20, 10]
margin: 0.3
enlarge: offset
robot: {start: [2, 5], goal: [18, 5], speed: 1.0, max_speed: 2.0, sensor_range: 6}
dynamic_obstacles:
  - shape: [[0.25, 0], [0.125, 0.2165], [-0.125, 0.2165], [-0.25, 0], [-0.125, -0.2165], [0.125, -0.2165]]
    start: [4.3, 5.1]
    appear: 2.05
    legs:
      - {velocity: [0, 0.8], duration: 5}
planner: {method: exact}
