rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    usv_planner.config: '{"scenario": "test/data/headon.yaml", "algorithm": "acols_oc",
      "iterations": 30, "time_budget": 0.0, "replan_period": 5.0, "commit_horizon":
      40.0, "replace_margin": 0.0, "deviation_limit": 75.0, "tracking_allowance":
      75.0, "time_margin": 20.0, "turn_radius": -1.0, "input_timeout": 1.0, "max_stamp_jump":
      60.0, "max_input_age": 10.0, "track_expiry": 60.0, "max_tracks": 50, "max_odom_speed":
      30.0, "odom_reanchor": 10.0, "goal_tolerance": 0.0, "seed": 7, "goal_x": NaN,
      "goal_y": NaN, "grid_resolution": 0.0, "w_energy": -1.0, "w_time": -1.0, "w_collision":
      -1.0, "w_delta_teta": -1.0, "use_scenario_obstacles": true, "escape_scale":
      0.25, "colregs": true, "drop_late_replans": false, "record": "test/data/headon",
      "run_id": ""}'
    usv_planner.output_fingerprint: d78668657f7908b2
    usv_planner.scenario_yaml: "# Test encounter (headon) for the planner's recorded-bag
      regression tests (test/test_replay.py).\n# Head-on: a vessel comes down the
      start-goal line from the goal.\n# 3 km x 3 km (31 x 31 points), two islands,
      small optimizer settings so a replan takes milliseconds.\n# Ship scale (SPEC
      §6): today's 300 m world x 10, 100 m cells, ship-sized domain.\n#\n# Generated
      by scripts/make_scenarios.py (edit that, not this file).\nname: headon\nbounds:
      {x_min: 0.0, x_max: 3000.0, y_min: 0.0, y_max: 3000.0}   # [m], ENU map frame\n\
      grid_resolution: 100.0                                   # [m per cell]\nstart:
      {x: 200.0, y: 1500.0, heading_deg: 0.0, speed: 5.0}   # [m], [deg CCW from +x],
      [m/s]\ngoal: {x: 2800.0, y: 1500.0}\nvessel_params: cybership2.yaml   # found
      in the package config/\nstatic_obstacles:            # [x, y, radius] in metres\n\
      \  - [1100.0, 2000.0, 250.0]\n  - [2000.0, 950.0, 250.0]\nvessels:         \
      \            # x, y [m], heading [deg], speed [m/s], length, beam [m]\n  - {id:
      1, x: 2900.0, y: 1550.0, heading_deg: 180.0, speed: 3.0, length: 150.0, beam:
      25.0}   # head-on\nship_domain:                 # eq. 12-15 and §4.4, sized
      for ships (SPEC §6)\n  t_sample: 60.0           # [s] eq. 13-14\n  r_min: 150.0\
      \             # [m]\n  dislimit: 500.0          # [m]\n  blue_scale: 1.5\n \
      \ green_scale: 2.0\n  p_red: 1.0\n  p_blue: 0.5e-4\n  p_green: 0.25e-4\n  usv_safety_distance:
      50.0 # [m] SD of eq. 10-11\n  side_ratio: 0.5          # side = clamp(0.5 V
      t, r_min, Dislimit): longer ahead\nweights: {energy: 0.3, time: 0.2, collision:
      1.0, delta_teta: 0.1, penalty_collision: 1.0, penalty_stop: 0.01}\noptimizer:
      {population: 12, iterations: 30, n_q: 2, n_best: 2, stop_duration: 20.0,\n \
      \          goal_tolerance: 75.0}\n"
  duration:
    nanoseconds: 120000000000
  files:
  - duration:
      nanoseconds: 120000000000
    message_count: 1863
    path: headon.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 1863
  relative_file_paths:
  - headon.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 605
    topic_metadata:
      name: /clock
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 1
    topic_metadata:
      name: /obstacles/static
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 606
    topic_metadata:
      name: /usv/odom
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 606
    topic_metadata:
      name: /obstacles/tracks
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 24
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  - message_count: 1
    topic_metadata:
      name: /goal_pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 10
    topic_metadata:
      name: /plan
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Path
      type_description_hash: 
        RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b
  - message_count: 10
    topic_metadata:
      name: /plan/markers
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: visualization_msgs/msg/MarkerArray
      type_description_hash: 
        RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
  version: 9
