# Test encounter (overtaking) for the planner's recorded-bag regression tests (test/test_replay.py).
# Overtaking: a slow vessel ahead on the start-goal line.
# 300 x 300 m, two islands, small optimizer settings so a replan takes milliseconds.
name: overtaking
bounds: {x_min: 0.0, x_max: 300.0, y_min: 0.0, y_max: 300.0}
grid_resolution: 10.0
start: {x: 20.0, y: 150.0, heading_deg: 0.0, speed: 5.0}
goal: {x: 280.0, y: 150.0}
vessel_params: cybership2.yaml   # found in the package config/
static_obstacles:
  - [110.0, 200.0, 25.0]
  - [200.0, 95.0, 25.0]
vessels:
  - {id: 1, x: 70.0, y: 150.0, heading_deg: 0.0, speed: 1.5, length: 25.0, beam: 6.0}
optimizer: {population: 12, iterations: 30, n_q: 2, n_best: 2}
