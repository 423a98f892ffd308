# paper-like Environment 1: generated with `gwac generate --like env1 --seed 3`, then the name set.
# Static obstacles, enlargement and moving obstacles as in the paper's Table I.
version: 1
name: paper-like Environment 1
world: [0.0, 0.0, 100.0, 100.0]
margin: 1.5
enlarge: bbox
robot:
  start: [5.0, 5.0]
  goal: [95.0, 90.0]
  speed: 1.5
  max_speed: 5.0
  sensor_range: 20.0
static_obstacles:
- - [50.885, 66.87]
  - [37.828, 73.186]
  - [30.804, 62.768]
  - [37.175, 55.868]
  - [47.785, 58.435]
- - [40.51, 21.882]
  - [29.558, 28.733]
  - [29.803, 12.299]
- - [71.74, 51.077]
  - [56.695, 44.403]
  - [69.143, 39.956]
- - [70.136, 55.792]
  - [74.905, 55.574]
  - [78.322, 65.365]
  - [74.041, 67.798]
  - [69.353, 68.641]
  - [63.898, 61.376]
- - [53.733, 20.151]
  - [57.179, 13.897]
  - [67.602, 14.032]
  - [72.218, 20.38]
  - [66.615, 28.337]
  - [57.537, 30.634]
- - [14.584, 24.653]
  - [21.514, 27.024]
  - [17.52, 36.72]
  - [10.255, 32.882]
  - [10.231, 28.589]
- - [10.949, 65.855]
  - [10.203, 57.016]
  - [22.634, 59.392]
  - [22.906, 65.87]
  - [17.177, 69.413]
- - [84.003, 52.324]
  - [93.231, 50.335]
  - [90.892, 59.971]
dynamic_obstacles:
- shape:
  - [1.498, 0.388]
  - [-1.317, 1.653]
  - [-1.53, -0.615]
  - [-0.227, -2.112]
  start: [19.598, 12.365]
  appear: 0.0
  legs:
  - velocity: [-0.6145, 0.2394]
    duration: 27.413
- shape:
  - [-1.013, 0.908]
  - [0.025, -1.211]
  - [1.231, 0.465]
  start: [49.763, 24.003]
  appear: 0.0
  legs:
  - velocity: [-0.7874, 0.3067]
    duration: 39.32
- shape:
  - [1.798, 0.628]
  - [-1.021, 1.55]
  - [-0.544, -1.754]
  start: [46.657, 30.112]
  appear: 0.0
  legs:
  - velocity: [-0.5187, 0.202]
    duration: 48.796
- shape:
  - [1.21, 1.15]
  - [-1.232, 0.599]
  - [-0.412, -1.628]
  - [1.341, -0.475]
  start: [83.466, 30.817]
  appear: 0.0
  legs:
  - velocity: [-1.0858, 0.4229]
    duration: 56.452
- shape:
  - [-0.969, 1.595]
  - [-1.609, -1.332]
  - [1.876, -0.35]
  start: [67.131, 34.654]
  appear: 0.0
  legs:
  - velocity: [-0.8312, 0.3238]
    duration: 29.905
- shape:
  - [-0.881, -0.288]
  - [0.769, -0.386]
  - [0.128, 1.026]
  start: [25.335, 13.052]
  appear: 0.0
  legs:
  - velocity: [-0.6871, 0.2676]
    duration: 35.589
- shape:
  - [-0.221, 1.699]
  - [-1.475, 0.527]
  - [-1.125, -1.123]
  - [1.591, -0.191]
  start: [96.692, 61.221]
  appear: 0.0
  legs:
  - velocity: [-0.484, 0.1885]
    duration: 83.764
- shape:
  - [0.489, 1.217]
  - [-1.609, 0.411]
  - [-0.107, -1.791]
  - [1.448, 0.064]
  start: [78.282, 24.383]
  appear: 0.0
  legs:
  - velocity: [-1.2502, 0.487]
    duration: 48.536
planner:
  method: ga
  seed: 3
  ga:
    population: 30
    generations: 100
    crossover: {generation: 0.7, individual: 0.6}
    mutation: {generation: 0.4, individual: 0.3}
    repair: {generation: 0.85, individual: 0.8}
    gene_inversion: {generation: 0.1, individual: 0.05}
    block_inversion: {generation: 0.05, individual: 0.5}
  dynamic: {trap_wait: 3.0, sensing_period: 0.1, speed_step: 0.1}
