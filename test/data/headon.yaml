# Test encounter (headon) for the planner's recorded-bag regression tests (test/test_replay.py).
# Head-on: a vessel comes down the start-goal line from the goal.
# 300 x 300 m, two islands, small optimizer settings so a replan takes milliseconds.
name: headon
bounds: {x_min: 0.0, x_max: 300.0, y_min: 0.0, y_max: 300.0}
grid_resolution: 10.0
start: {x: 20.0, y: 150.0, heading_deg: 0.0, speed: 5.0}
goal: {x: 280.0, y: 150.0}
vessel_params: cybership2.yaml   # found in the package config/
static_obstacles:
  - [110.0, 200.0, 25.0]
  - [200.0, 95.0, 25.0]
vessels:
  - {id: 1, x: 290.0, y: 155.0, heading_deg: 180.0, speed: 3.0, length: 30.0, beam: 8.0}
optimizer: {population: 12, iterations: 30, n_q: 2, n_best: 2}
