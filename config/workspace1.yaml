# Workspace 1 (paper §6.1, Table 1): 9 static obstacles, 4 moving vessels, population 30.
# The paper does not publish its obstacle positions; this layout is ours. The straight
# start-goal line is blocked by an island, and the vessels are placed so that each meets the
# straight line when a 5 m/s USV would: head-on (vessel 1), crossing from starboard (2),
# crossing from port (3), and a slow vessel ahead to overtake (4).
name: workspace1
bounds: {x_min: 0.0, x_max: 1000.0, y_min: 0.0, y_max: 1000.0}   # [m], ENU map frame
grid_resolution: 10.0                                              # [m per cell]
start: {x: 50.0, y: 500.0, heading_deg: 0.0, speed: 5.0}           # [m], [deg CCW from +x], [m/s]
goal: {x: 950.0, y: 500.0}
vessel_params: cybership2.yaml
static_obstacles:            # [x, y, radius] in metres
  - [200.0, 560.0, 40.0]
  - [300.0, 420.0, 45.0]
  - [420.0, 600.0, 50.0]
  - [480.0, 380.0, 35.0]
  - [600.0, 520.0, 45.0]
  - [680.0, 300.0, 50.0]
  - [720.0, 680.0, 40.0]
  - [820.0, 450.0, 40.0]
  - [880.0, 600.0, 30.0]
vessels:                     # x, y [m], heading [deg], speed [m/s], length, beam [m]
  - {id: 1, x: 980.0, y: 515.0, heading_deg: 180.0, speed: 4.0, length: 60.0, beam: 12.0}
  - {id: 2, x: 350.0, y: 230.0, heading_deg: 90.0, speed: 4.5, length: 45.0, beam: 10.0}
  - {id: 3, x: 750.0, y: 990.0, heading_deg: -90.0, speed: 3.5, length: 80.0, beam: 15.0}
  - {id: 4, x: 170.0, y: 500.0, heading_deg: 0.0, speed: 2.0, length: 30.0, beam: 8.0}
ship_domain:                 # eq. 12-15 and §4.4
  t_sample: 10.0             # [s]
  r_min: 20.0                # [m]
  dislimit: 80.0             # [m]
  blue_scale: 1.5
  green_scale: 2.0
  p_red: 1.0
  p_blue: 0.5e-4
  p_green: 0.25e-4
  usv_safety_distance: 10.0  # [m]
weights: {energy: 0.3, time: 0.2, collision: 1.0, delta_teta: 0.1, penalty_collision: 1.0, penalty_stop: 0.01}
optimizer:                   # §4.1, §5, §6.1
  population: 30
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
