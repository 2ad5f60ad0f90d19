"""The planner's parameters, declared once (rclpy-free): the table of ``planner_node``'s ROS
parameters (name, default, description with unit, range; the one table format of
:mod:`usv_interfaces_py.params`) and the calibrated constants behind its defaults.

Every default of the closed-loop planner is read from here: :class:`usv_planner.flight.
FlightParams`, :class:`usv_planner.replanner.Replanner`, :class:`usv_planner.config.
PlannerConfig` (the node's validated config), ``config/planner.yaml`` (a test holds it to
this table) and the benches' command lines. :func:`default` gives one value.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from usv_interfaces_py.params import Param

from .algorithms import ALGORITHMS

__all__ = ['PARAMETERS', 'DEFAULTS', 'default', 'TRACKING_ALLOWANCE_M', 'TIME_MARGIN_S',
           'TURN_RADIUS_FACTOR', 'PKG_CONFIG']

#: the repository's (or installed package's) config/ directory
PKG_CONFIG = Path(__file__).resolve().parent.parent / 'config'
_NAN = math.nan

#: [m] how far the ship strays from a flyable plan, beyond its hull (SPEC §7): measured by
#: ``bench/bench_tracking.py`` section 6 for the default vessel (CyberShip II at 1:70) flying
#: the planner's own fillet paths of grid turn sequences at 2.5, 5 and 7.5 m/s: single turns
#: 38-45 m, S-turns 60-73 m (max 73.3 m); rounded up. Since the autopilot's intercept cap and
#: yaw-rate feedforward (commit f2563fb) the largest is 61.0 m; the allowance is kept
TRACKING_ALLOWANCE_M = 75.0
#: [s] the schedule-slip margin (Replanner ``time_margin_s``): how far off its plan's schedule
#: the ship may run, in time -- it needs 24-29 s to change speed by a mode (SPEC §6). On the
#: random worlds of bench/bench_untuned.py (seeds 0-59 x 2): 113/120 safe with 20 s; 0 s gave
#: 110/120 (with a shorter time limit), 10 s 9 unsafe runs in the first 92 (README)
TIME_MARGIN_S = 20.0
#: fillet radius of the flyable path in units of the vessel's steady turning radius at cruise
#: (5 m/s, full rudder): twice it leaves the autopilot rudder to spare (SPEC §6)
#: calibration: bench/bench_tracking.py sections 1 (turning radius) and 4 (tracking by radius)
TURN_RADIUS_FACTOR = 2.0
#: The node's ROS parameters, declared once (:mod:`usv_interfaces_py.params`).
PARAMETERS: tuple[Param, ...] = (
    Param('scenario', str(PKG_CONFIG / 'workspace1.yaml'),
          'base scenario file: bounds, grid resolution, ship domain, weights and optimizer '
          'parameters (its start/vessels are replaced by odometry/tracks)'),
    Param('algorithm', 'acols_oc', 'optimizer: ' + ', '.join(ALGORITHMS)),
    Param('iterations', 50, 'optimizer iterations per replan', 1, 1_000_000),
    Param('time_budget', 0.0, 'wall-clock budget per replan [s]; 0 = use iterations '
          '(> 0 is not reproducible)', 0.0, 3600.0),
    Param('replan_period', 20.0, 'sim time between replans [s]; replan k is at k * period '
          '(one 100 m grid step at 5 m/s)', 0.01, 3600.0),
    Param('commit_horizon', 40.0, 'replans start where the USV will be this far ahead on the '
          'plan in force [s sim]; 0 = always from the odometry', 0.0, 3600.0),
    Param('replace_margin', 0.02, 'a new plan replaces the one in force only when it lowers '
          'the objective by this fraction (or the one in force became infeasible)', 0.0, 1.0),
    Param('deviation_limit', TRACKING_ALLOWANCE_M, 'farther than this from where the plan puts '
          'it now, the USV is off its plan and the next replan starts from the odometry [m] '
          '(default: the tracking allowance)', 0.0, 1.0e5),
    Param('tracking_allowance', TRACKING_ALLOWANCE_M, 'how far the ship strays from a plan '
          'beyond its hull [m] (bench/bench_tracking.py); the planning margin is half the hull '
          'length plus this, added to the safety distance for planning only', 0.0, 1.0e4),
    Param('time_margin', TIME_MARGIN_S, 'schedule-slip margin [s]: for planning, each vessel\'s '
          'domain grows fore and aft by its speed times this, so that a USV some seconds off '
          'its plan\'s schedule still clears the domains it was planned to pass',
          0.0, 600.0),
    Param('turn_radius', -1.0, 'fillet radius of the published path [m]; -1 = '
          f'{TURN_RADIUS_FACTOR:g} x the vessel\'s turning radius at 5 m/s, 0 = publish the '
          'grid path', -1.0, 1.0e5),
    Param('input_timeout', 1.0, 'until a first /obstacles/tracks arrives, plan without vessels '
          'once odometry is this far past the replan time [s sim]', 0.0, 3600.0),
    Param('max_stamp_jump', 60.0, 'inputs stamped more than this after the last accepted '
          'odometry are from the future and refused [s sim]', 0.001, 1.0e6),
    Param('max_input_age', 10.0, 'a replan whose last valid tracks are older than this reports '
          'them stale (ERROR; it still plans on them, moved at their velocity) [s sim]',
          0.0, 1.0e6),
    Param('track_expiry', 60.0, 'tracks older than this at a replan have aged out: the replan '
          'plans without them and reports it (ERROR) [s sim]', 0.0, 1.0e6),
    Param('max_tracks', 50, 'most vessels one replan plans on: the nearest by time to CPA '
          '(usv_interfaces_py.plausibility.nearest_tracks); the rest are left out and counted '
          'in /diagnostics (WARN)', 1, 100_000),
    Param('max_odom_speed', 30.0, 'odometry farther from the last accepted than this speed x '
          'the time between their stamps + 50 m is a jump the ship cannot make and refused '
          '(until the new positions agree for odom_reanchor) [m/s]; 0 = off', 0.0, 1.0e4),
    Param('odom_reanchor', 10.0, 'refused jumped odometry that agrees with itself this long is '
          'taken as the new position (a position reset) [s sim]', 0.0, 1.0e6),
    Param('goal_tolerance', 0.0, 'within this of the goal the planner reports "goal reached" '
          'and stops replanning until a new goal [m]; 0 = one USV length (as the simulator)',
          0.0, 1.0e5),
    Param('seed', 0, 'random seed; replan k uses seed + k', 0, 2**31 - 1),
    Param('goal_x', _NAN, 'goal x [m] in map; NaN = wait for /goal_pose (which always '
          'overrides)'),
    Param('goal_y', _NAN, 'goal y [m] in map; NaN = wait for /goal_pose'),
    Param('grid_resolution', 0.0, 'grid resolution override [m per cell]; 0 = the '
          'scenario\'s', 0.0, 1000.0),
    Param('w_energy', -1.0, 'objective weight W1 (energy); -1 = the scenario\'s', -1.0, 1.0e6),
    Param('w_time', -1.0, 'objective weight W2 (time); -1 = the scenario\'s', -1.0, 1.0e6),
    Param('w_collision', -1.0, 'objective weight W3 (Sigma P_i C_i); -1 = the scenario\'s',
          -1.0, 1.0e6),
    Param('w_delta_teta', -1.0, 'objective weight W4 (DeltaTeta); -1 = the scenario\'s',
          -1.0, 1.0e6),
    Param('use_scenario_obstacles', True, 'plan around the scenario file\'s static obstacles '
          'until a /obstacles/static message arrives'),
    Param('escape_scale', 0.25, 'when the USV is already inside an island\'s margin (that '
          'island shrinks), a vessel\'s red zone (domains sized at this fraction) or just '
          'outside the bounds, plan the way out (diagnostics WARN); 0 = off (no plan then)',
          0.0, 1.0),
    Param('colregs', True, 'plan each vessel\'s ship domain by its COLREG role (give-way: '
          'astern of its bow, head-on: port to port, stand-on: hold course until it is seen '
          'not to act; usv_planner.colregs); false = the paper\'s symmetric domains'),
    Param('drop_late_replans', False, 'when planning falls behind, skip to the newest replan '
          'time (not reproducible)'),
    Param('record', '', 'bag directory to record every input and output topic to (MCAP); '
          '\'\' = off'),
    Param('run_id', '', 'this run\'s identity in every /diagnostics report (key run_id), '
          'which a simulator given the same run_id checks; \'\' = <scenario name>:<start '
          'time>:<pid>'),
)


#: ``{name: default}`` of :data:`PARAMETERS`
DEFAULTS: dict[str, Any] = {p.name: p.default for p in PARAMETERS}


def default(name: str) -> Any:
    """The default of parameter ``name`` (KeyError for a name not in the table)."""
    return DEFAULTS[name]
