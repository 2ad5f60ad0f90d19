# Workspace 2 (paper Table 2): 15 static obstacles, 7 moving vessels, population 50.
# Our own layout (the paper's is not published): two head-on, four crossing vessels and one
# to overtake, each placed to meet the straight start-goal line when a 5 m/s USV would.
name: workspace2
bounds: {x_min: 0.0, x_max: 1000.0, y_min: 0.0, y_max: 1000.0}
grid_resolution: 10.0
start: {x: 50.0, y: 500.0, heading_deg: 0.0, speed: 5.0}
goal: {x: 950.0, y: 500.0}
vessel_params: cybership2.yaml
static_obstacles:
  - [180.0, 450.0, 35.0]
  - [250.0, 600.0, 40.0]
  - [330.0, 480.0, 30.0]
  - [400.0, 350.0, 45.0]
  - [420.0, 650.0, 40.0]
  - [520.0, 520.0, 45.0]
  - [560.0, 250.0, 40.0]
  - [600.0, 720.0, 45.0]
  - [650.0, 420.0, 35.0]
  - [720.0, 580.0, 40.0]
  - [780.0, 300.0, 35.0]
  - [820.0, 700.0, 30.0]
  - [860.0, 480.0, 35.0]
  - [300.0, 250.0, 30.0]
  - [150.0, 750.0, 40.0]
vessels:
  - {id: 1, x: 950.0, y: 510.0, heading_deg: 180.0, speed: 5.0, length: 70.0, beam: 14.0}
  - {id: 2, x: 265.3, y: 303.0, heading_deg: 80.0, speed: 4.0, length: 45.0, beam: 10.0}
  - {id: 3, x: 733.4, y: 972.7, heading_deg: -100.0, speed: 4.0, length: 80.0, beam: 15.0}
  - {id: 4, x: 140.2, y: 494.8, heading_deg: 5.0, speed: 2.0, length: 30.0, beam: 8.0}
  - {id: 5, x: 1090.0, y: 84.3, heading_deg: 120.0, speed: 3.0, length: 50.0, beam: 11.0}
  - {id: 6, x: 1163.6, y: 427.1, heading_deg: 170.0, speed: 3.0, length: 40.0, beam: 9.0}
  - {id: 7, x: 290.5, y: 724.3, heading_deg: -60.0, speed: 3.5, length: 35.0, beam: 8.0}
ship_domain:
  t_sample: 10.0
  r_min: 20.0
  dislimit: 80.0
  blue_scale: 1.5
  green_scale: 2.0
  p_red: 1.0
  p_blue: 0.5e-4
  p_green: 0.25e-4
  usv_safety_distance: 10.0
weights: {energy: 0.3, time: 0.2, collision: 1.0, delta_teta: 0.1, penalty_collision: 1.0, penalty_stop: 0.01}
optimizer:
  population: 50
  iterations: 10000
  alpha: 1.0
  beta_start: 1.0
  beta_end: 2.0
  evaporation: 0.5
  q: 0.5
  tau0: 0.5
  n_deposit: 3
  n_q: 3
  n_best: 3
