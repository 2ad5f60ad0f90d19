# planner_node parameters (usv_planner/node.py: PARAMETERS has every one with its range).
# python -m usv_planner.node --ros-args --params-file config/planner.yaml -p goal_x:=9500.0 -p goal_y:=5000.0
planner_node:
  ros__parameters:
    use_sim_time: true            # /clock from the simulator (or a bag replay)
    scenario: config/workspace1.yaml   # bounds, grid, ship domain, weights, optimizer params
    algorithm: acols_oc           # aco | acols_out_teta | acols_curve_path | acols_oc | pso
    iterations: 50                # per replan
    time_budget: 0.0              # [s wall] per replan; 0 = use iterations (reproducible)
    replan_period: 20.0           # [s sim]; replan k is at k * replan_period (one 100 m step at 5 m/s)
    commit_horizon: 40.0          # [s sim] replans start this far ahead on the plan in force (0 = from odometry)
    replace_margin: 0.02          # a new plan must lower the objective by this fraction to replace the one in force
    deviation_limit: 75.0         # [m] farther than this off the plan: replan from the odometry
    tracking_allowance: 75.0      # [m] planning margin = half the hull + this (bench/bench_tracking.py)
    time_margin: 20.0             # [s] domains grow fore and aft by V x this, for planning (schedule slip)
    turn_radius: -1.0             # [m] fillets of the published path; -1 = 2 x the turning radius at 5 m/s; 0 = grid path
    input_timeout: 1.0            # [s sim] until a first tracks message: plan without vessels this far past
    max_stamp_jump: 60.0          # [s sim] inputs stamped this far after the node's clock or the last odometry are refused (future)
    max_input_age: 10.0           # [s sim] last valid tracks older than this at a replan: ERROR (stale)
    track_expiry: 60.0            # [s sim] last valid tracks older than this: not planned on (ERROR, aged out)
    max_tracks: 50                # most vessels per replan: the nearest by time to CPA (WARN when more)
    max_odom_speed: 30.0          # [m/s] odometry jumps beyond this x dt + 50 m are refused; 0 = off
    odom_reanchor: 10.0           # [s sim] refused jumped odometry that agrees with itself this long is taken
    goal_tolerance: 0.0           # [m] "goal reached" within this (no more replans); 0 = one USV length
    seed: 0                       # replan k uses seed + k
    goal_x: .nan                  # [m]; NaN = wait for /goal_pose (a /goal_pose always overrides)
    goal_y: .nan
    grid_resolution: 0.0          # [m per cell]; 0 = the scenario's
    w_energy: -1.0                # objective weights W1..W4; -1 = the scenario's
    w_time: -1.0
    w_collision: -1.0
    w_delta_teta: -1.0
    use_scenario_obstacles: true  # the scenario's static obstacles until /obstacles/static arrives
    escape_scale: 0.25            # inside a margin/red zone/just outside: plan the way out, domains x this (0 = off)
    colregs: true                 # plan domains by COLREG role (give-way astern, head-on port to port, stand-on holds); false = symmetric
    drop_late_replans: false      # true: skip to the newest replan time when behind (not reproducible)
    record: ''                    # bag directory (MCAP) to record all topics to; '' = off
    run_id: ''                    # in every /diagnostics report; '' = <scenario>:<start time>:<pid>
