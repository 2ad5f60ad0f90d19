# Test encounter (crossing) for the planner's recorded-bag regression tests (test/test_replay.py).
# Crossing: a vessel crosses the start-goal line from starboard when the USV gets there.
# 300 x 300 m, two islands, small optimizer settings so a replan takes milliseconds.
name: crossing
bounds: {x_min: 0.0, x_max: 300.0, y_min: 0.0, y_max: 300.0}
grid_resolution: 10.0
start: {x: 20.0, y: 150.0, heading_deg: 0.0, speed: 5.0}
goal: {x: 280.0, y: 150.0}
vessel_params: cybership2.yaml   # found in the package config/
static_obstacles:
  - [110.0, 200.0, 25.0]
  - [200.0, 95.0, 25.0]
vessels:
  - {id: 1, x: 150.0, y: 40.0, heading_deg: 90.0, speed: 3.0, length: 30.0, beam: 8.0}
optimizer: {population: 12, iterations: 30, n_q: 2, n_best: 2}
