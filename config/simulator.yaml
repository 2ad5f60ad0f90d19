# simulator_node parameters (usv_sim/node.py; declared once in usv_sim/node_config.py).
# Run: python -m usv_sim.node --ros-args --params-file config/simulator.yaml
# All times are simulation time unless marked wall. Doubles must be written with a decimal
# point here (1.0, not 1); on the command line `-p dt:=1` is accepted.
simulator_node:
  ros__parameters:
    # Scenario YAML: a path, or a file name looked up in ./config, the repository's config/
    # and the installed share/usv_planner/config.
    scenario: workspace1.yaml
    # Vessel-parameter YAML (CyberShip II); empty = the file the scenario names.
    vessel_params: ''
    # Integration step [s], 0.001 .. 1.0.
    dt: 0.05
    # Sim seconds per wall second; 0 or negative = as fast as possible.
    real_time_factor: 10.0
    # /usv/odom, /obstacles/tracks and /usv/power rate [Hz of sim time], at most 1/dt.
    publish_rate: 10.0
    # End of the run [s]; the summary is written then (or when the goal is reached).
    time_limit: 600.0
    # true: write the summary and exit 0 at the goal or the time limit; false: write it then
    # and keep simulating until SIGINT/SIGTERM.
    exit_on_finish: true
    # Summary JSON file; empty = <record>/summary.json if record is set, else none.
    summary_path: ''
    # Directory for an MCAP rosbag2 bag of every topic published and /plan (must not
    # exist); empty = no recording.
    record: ''
    # Tracker noise on /obstacles/tracks: 1-sigma position [m] and velocity [m/s] noise.
    tracker_sigma_pos: 0.0
    tracker_sigma_vel: 0.0
    # Seed of the tracker-noise generator (same seed, same noise).
    seed: 0
    # Hold the clock, the traffic and the USV at the start until the first plan arrives, for
    # at most this long [s wall], so a cold JIT compile in the planner changes nothing.
    # 0 = do not wait (no plan: slow to a stop).
    wait_for_plan: 600.0
    # While holding for the first plan, also wait until the live bridge (usv_demo --foxglove
    # sets this) has matched every topic of the simulator's it serves.
    wait_for_live: false
    # Distance to the goal that counts as reached [m]; 0 = one USV length (87.9 m at 1:70).
    goal_tolerance: 0.0
    # A /plan stamped (header) more than this before the sim time, or whose poses all lie
    # that far in the past, is refused [s sim]; so are plans off the map by more than two USV
    # lengths and plans faster than the top speed (the last good plan stays).
    plan_max_age: 60.0
    # Lockstep with the planner: its replan_period [s sim]. The clock holds at each replan
    # until the planner has reported it on /diagnostics (and its plan has arrived), so plans
    # take effect when they were planned for however long they took; 0 = off (usv_demo sets
    # it to its --replan-period).
    lockstep_period: 0.0
    # Longest hold for one replan [s wall]; then the clock goes on with a warning.
    lockstep_timeout: 10.0
    # The run this simulator belongs to (usv_demo sets it, and the planner's, to
    # <scenario>:<start time>:<pid>): only planner reports carrying it count; "" = any.
    run_id: ''
    # Vessel behaviours: passive = as in the scenario file; compliant = every vessel gives
    # way to the USV by the rules (alters 35 deg to starboard, usv_sim/traffic.py); mixed =
    # vessels with odd ids do, even ids do not.
    traffic: passive
    # /scene/markers period [s sim]: islands and safety margins, the USV's and the vessels'
    # hulls, the vessels' red/blue/green zones, the plan in force and the flown track (a
    # visualization_msgs/MarkerArray for RViz, Foxglove and bag viewers); 0 = off.
    scene_period: 5.0
