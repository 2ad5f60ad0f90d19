# Test encounter for the planner's give-way by stopping (test/test_flight.py): random world 5's
# start (bench/bench_untuned.py) without its islands. A 284 m ship crosses from starboard at
# 6.8 m/s, 1.2 km off at t = 0, on the course the goal lies on; a turn to starboard for it
# leaves no plan clear of its domain, a turn to port would be the rules' one named wrong.
name: give_way_stop
bounds: {x_min: 0.0, x_max: 8000.0, y_min: 0.0, y_max: 8000.0}   # [m], ENU map frame
grid_resolution: 100.0                                   # [m per cell]
start: {x: 6010.0, y: 5070.0, heading_deg: 138.0, speed: 5.0}   # [m], [deg CCW from +x], [m/s]
goal: {x: 2060.0, y: 1810.0}
vessel_params: cybership2.yaml   # found in the package config/
static_obstacles: []
vessels:                     # x, y [m], heading [deg], speed [m/s], length, beam [m]
  - {id: 5, x: 6317.0, y: 6269.6, heading_deg: -128.7, speed: 6.8, length: 284.0, beam: 47.3}
ship_domain:                 # eq. 12-15 and §4.4, sized for ships (SPEC §6)
  t_sample: 60.0           # [s] eq. 13-14
  r_min: 150.0             # [m]
  dislimit: 500.0          # [m]
  blue_scale: 1.5
  green_scale: 2.0
  p_red: 1.0
  p_blue: 0.5e-4
  p_green: 0.25e-4
  usv_safety_distance: 50.0 # [m] SD of eq. 10-11
  side_ratio: 0.5          # side = clamp(0.5 V t, r_min, Dislimit): longer ahead
weights: {energy: 0.3, time: 0.2, collision: 1.0, delta_teta: 0.1, penalty_collision: 1.0, penalty_stop: 0.01}
optimizer: {population: 30, iterations: 10000, alpha: 1.0, beta_start: 1.0, beta_end: 2.0, evaporation: 0.5, q: 0.5, tau0: 0.5, n_deposit: 3, n_q: 3, n_best: 3, stop_duration: 20.0, goal_tolerance: 75.0}
