# Closed-loop integration test (test/test_closed_loop.py): open water with one island off the
# line and one vessel crossing well ahead of the USV, so that the 88 m CyberShip II prototype
# (whose full-rudder turn is about 150 m across) can fly the plan. Small optimizer settings so
# a replan takes milliseconds.
name: closed_loop
bounds: {x_min: 0.0, x_max: 700.0, y_min: 0.0, y_max: 300.0}
grid_resolution: 10.0
start: {x: 30.0, y: 150.0, heading_deg: 0.0, speed: 5.0}
goal: {x: 650.0, y: 150.0}
vessel_params: cybership2.yaml
static_obstacles:
  - [330.0, 250.0, 30.0]
vessels:
  - {id: 1, x: 600.0, y: 20.0, heading_deg: 90.0, speed: 4.0, length: 40.0, beam: 9.0}
optimizer: {population: 16, iterations: 30, n_q: 2, n_best: 2}
