"""``planner_node``: the ROS 2 adapter around :class:`usv_planner.replanner.Replanner`.

Run::

    python -m usv_planner.node --ros-args --params-file config/planner.yaml \\
        -p goal_x:=950.0 -p goal_y:=500.0

Subscribes ``/usv/odom``, ``/obstacles/tracks``, ``/obstacles/static`` (transient local) and
``/goal_pose``; publishes ``/plan`` (transient local; pose stamps are planned arrival times,
orientation the heading), ``/plan/markers`` and ``/diagnostics`` (SPEC §4).

When it replans (determinism)
-----------------------------
Replans are scheduled on the *stamps of the inputs*, not on message arrival: replan ``k``
is for sim time ``t_k = k * replan_period`` and runs once an odometry message stamped after
``t_k`` has arrived and a tracks message stamped after ``t_k`` has arrived (if no tracks
message has ever arrived -- no tracker -- once the odometry has passed
``t_k + input_timeout``; after that the planner waits for tracks, and says so in
``/diagnostics``, rather than plan on stale ones). It then plans from the latest
odometry stamped ``<= t_k`` (the plan starts at that odometry's stamp), the latest tracks
stamped ``<= t_k`` (moved at constant velocity to the odometry's stamp), and the latest goal
and static obstacles whose time is ``<= t_k`` (their header stamp; an unstamped one counts
from the odometry stamp current when it arrived). Replan ``k`` uses ``seed + k``. Since every
topic arrives in order over a reliable connection, the inputs of replan ``k`` do not depend
on thread timing or delivery order across topics, so replaying a recorded bag into a fresh
planner with the same parameters reproduces its plans (see usv_interfaces_py.replay).
Limits: ``time_budget > 0`` (iterations depend on the machine) and
``drop_late_replans`` (skips depend on timing) are not reproducible; a goal or static map
that arrives within one message of a replan time may race with it.

Planning runs in a worker thread (the numba kernels release the GIL), so subscriptions and
recording keep running while it plans; the JIT is warmed up in that thread before the
first plan.
"""

from __future__ import annotations

import difflib
import functools
import json
import math
import os
import sys
import threading
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
import yaml
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from usv_interfaces_py import topics as T
from usv_interfaces_py.bag import message_class
from usv_interfaces_py.convert import (array_to_path, cloud_to_static, cloud_to_tracks,
                                       delete_all_marker, make_diagnostic_array, odom_to_array,
                                       pose_stamped_to_goal, sec_to_stamp, ship_domain_markers,
                                       static_obstacle_markers, track_markers)
from usv_interfaces_py.domain import domain_axes
from usv_interfaces_py.errors import ConversionError, RecorderError
from usv_interfaces_py.params import (ConfigError, Param, check_output_path,
                                      declare_parameters, init_rclpy, validate_values)
from usv_interfaces_py.plausibility import check_frame, goal_in_island, nearest_tracks
from usv_interfaces_py.recording import BagRecorder
from usv_interfaces_py.scenario import (ScenarioError, load_scenario, scenario_from_dict,
                                        vessel_params_path)
from usv_interfaces_py.spin import spin_until_shutdown
from usv_interfaces_py.topics import DIAGNOSTICS, MARKERS, PLAN, TOPIC_TYPES, qos_for
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.manoeuvring import check_grid_suits_vessel
from usv_sim.simulation import default_goal_tolerance

from .optimizers import ALGORITHMS
from .flight import (TIME_MARGIN_S, TRACKING_ALLOWANCE_M, TURN_RADIUS_FACTOR, Flight,
                     FlightParams, FlightPlanner, vessel_defaults)
from .replanner import ReplanResult, Replanner, ReplannerError, code_fingerprint
from .schedule import ReplanSchedule

__all__ = ['PlannerConfig', 'PlannerNode', 'ConfigError', 'main', 'PARAMETERS']

_PKG_CONFIG = Path(__file__).resolve().parent.parent / 'config'
NODE_NAME = 'planner_node'
DIAG_NAME = T.PLANNER_STATUS
_NAN = float('nan')
INPUT_DEPTH = 200  # subscription depth of /usv/odom and /obstacles/tracks
REFUSAL_REPORT_S = 1.0  # [s wall] at most one log line and ERROR status per topic per second
T_ODOM, T_TRACKS = '/usv/odom', '/obstacles/tracks'


#: The node's ROS parameters, declared once (:mod:`usv_interfaces_py.params`).
PARAMETERS: tuple[Param, ...] = (
    Param('scenario', str(_PKG_CONFIG / 'workspace1.yaml'),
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


@dataclass(frozen=True)
class PlannerConfig:
    """The planner node's parameters, validated (see :data:`PARAMETERS`, which holds their
    defaults, units and ranges); build with :meth:`from_values`."""

    scenario: str
    algorithm: str
    iterations: int
    time_budget: float
    replan_period: float
    commit_horizon: float
    replace_margin: float
    deviation_limit: float
    tracking_allowance: float
    time_margin: float
    turn_radius: float
    input_timeout: float
    max_stamp_jump: float
    max_input_age: float
    track_expiry: float
    max_tracks: int
    max_odom_speed: float
    odom_reanchor: float
    goal_tolerance: float
    seed: int
    goal_x: float
    goal_y: float
    grid_resolution: float
    w_energy: float
    w_time: float
    w_collision: float
    w_delta_teta: float
    use_scenario_obstacles: bool
    escape_scale: float
    colregs: bool
    drop_late_replans: bool
    record: str
    run_id: str

    @property
    def goal(self) -> tuple[float, float] | None:
        if math.isfinite(self.goal_x) and math.isfinite(self.goal_y):
            return (self.goal_x, self.goal_y)
        return None

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> PlannerConfig:
        """Validate ``{name: value}`` (missing names take their defaults); raises ConfigError
        naming the first bad parameter."""
        config = cls(**validate_values(PARAMETERS, values))
        config.validate()
        return config

    def validate(self) -> None:
        """Raise ConfigError naming the first bad parameter (the checks beyond the table)."""
        if self.algorithm not in ALGORITHMS:
            raise ConfigError('algorithm', self.algorithm,
                              f'must be one of {", ".join(ALGORITHMS)}')
        for name in ('w_energy', 'w_time', 'w_collision', 'w_delta_teta'):
            v = getattr(self, name)
            if v != -1.0 and not v >= 0.0:
                raise ConfigError(name, v, 'must be >= 0 (or -1 for the scenario\'s weight)')
        if math.isfinite(self.goal_x) != math.isfinite(self.goal_y):
            name = 'goal_y' if math.isfinite(self.goal_x) else 'goal_x'
            raise ConfigError(name, getattr(self, name),
                              'set both goal_x and goal_y, or neither (NaN)')
        if self.record:
            check_output_path('record', self.record, directory=True)
        if self.turn_radius != -1.0 and self.turn_radius < 0:
            raise ConfigError('turn_radius', self.turn_radius, 'must be >= 0 (or -1 for the '
                              'default)')

    def vessel(self, base):
        """The vessel parameters the base scenario names (raises ConfigError)."""
        try:
            return load_vessel_params(vessel_params_path(base))
        except (FileNotFoundError, ValueError, ScenarioError) as exc:
            raise ConfigError('scenario', self.scenario, f'vessel parameters: {exc}') from None

    def goal_tolerance_m(self, base) -> float:
        """The goal tolerance [m]: the parameter, or one hull length (as the simulator)."""
        if self.goal_tolerance > 0:
            return self.goal_tolerance
        return default_goal_tolerance(self.vessel(base))

    def schedule(self, base) -> ReplanSchedule:
        """The replan schedule these parameters describe (goals checked against ``base``)."""
        return ReplanSchedule(self.replan_period, input_timeout_s=self.input_timeout,
                              goal=self.goal, drop_late=self.drop_late_replans,
                              max_stamp_jump_s=self.max_stamp_jump, bounds=base.bounds,
                              chart=(base.static_obstacles if self.use_scenario_obstacles
                                     else None),
                              safety_distance_m=base.ship_domain.usv_safety_distance,
                              max_jump_speed_mps=self.max_odom_speed,
                              reanchor_s=self.odom_reanchor)

    def flight_planner(self, base) -> FlightPlanner:
        """The FlightPlanner these parameters describe, on the base scenario ``base``
        (raises ConfigError; a grid the vessel cannot fly is refused here, SPEC §6)."""
        params = self.vessel(base)
        why = check_grid_suits_vessel(base.grid_resolution, params)
        if why:
            raise ConfigError('scenario', self.scenario, why)
        margin, radius = vessel_defaults(params, tracking_allowance_m=self.tracking_allowance)
        try:
            replanner = Replanner(base, algorithm=self.algorithm,
                                  iterations_per_replan=self.iterations,
                                  time_budget_s=self.time_budget, seed=self.seed,
                                  use_scenario_obstacles=self.use_scenario_obstacles,
                                  escape_scale=self.escape_scale, margin_m=margin,
                                  time_margin_s=self.time_margin)
            flight = FlightParams(commit_horizon_s=self.commit_horizon,
                                  replace_margin=self.replace_margin,
                                  deviation_m=self.deviation_limit,
                                  turn_radius_m=radius if self.turn_radius < 0
                                  else self.turn_radius, colregs=self.colregs)
        except ReplannerError as exc:
            raise ConfigError('planner', None, str(exc)) from None
        return FlightPlanner(replanner, flight)

    def load_scenario(self):
        """The base scenario with the overrides applied (raises ConfigError)."""
        try:
            base = load_scenario(self.scenario)
        except ScenarioError as exc:
            detail = exc.reason if exc.field == 'scenario' else str(exc)
            raise ConfigError('scenario', self.scenario, detail) from None
        weights = base.weights
        for name, field_name in (('w_energy', 'energy'), ('w_time', 'time'),
                                 ('w_collision', 'collision'),
                                 ('w_delta_teta', 'delta_teta')):
            v = getattr(self, name)
            if v >= 0.0:
                weights = replace(weights, **{field_name: v})
        base = replace(base, weights=weights)
        if self.grid_resolution > 0:
            data = yaml.safe_load(Path(self.scenario).read_text())
            data['grid_resolution'] = self.grid_resolution
            try:
                base = replace(scenario_from_dict(data, source=self.scenario), weights=weights)
            except ScenarioError as exc:
                raise ConfigError('grid_resolution', self.grid_resolution, str(exc)) from None
        if self.goal is not None:
            x0, x1, y0, y1 = base.bounds
            if not (x0 <= self.goal_x <= x1 and y0 <= self.goal_y <= y1):
                raise ConfigError('goal_x/goal_y', (self.goal_x, self.goal_y),
                                  f'outside the scenario bounds {list(base.bounds)}')
            why = goal_in_island(self.goal, base.static_obstacles,
                                 base.ship_domain.usv_safety_distance)
            if why is not None:
                raise ConfigError('goal_x/goal_y', (self.goal_x, self.goal_y), why)
        return base


def _stamp_s(stamp) -> float:
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def feed(schedule: ReplanSchedule, topic: str, msg, clock_s: float | None = None) -> str | None:
    """Give one input message to the schedule, as the node does (replay does the same, so
    that it refuses what the node refused); ``clock_s`` is the receiver's clock [s] (None:
    none to judge stamps by). Returns why it was refused whole, or None."""
    try:
        stamp = _stamp_s(msg.header.stamp)
        frame = msg.header.frame_id
        if topic == T.GOAL:
            return schedule.add_goal(stamp, pose_stamped_to_goal(msg), frame_id=frame,
                                     clock_s=clock_s)
        if topic == T.ODOM:
            return check_frame(topic, frame) or schedule.add_odom(stamp, odom_to_array(msg),
                                                                  clock_s=clock_s)
    except ConversionError as exc:
        return str(exc)
    add, read = ((schedule.add_tracks, cloud_to_tracks) if topic == T.TRACKS
                 else (schedule.add_static, cloud_to_static))
    # a cloud in another frame is refused whole like an unreadable one: the topic has spoken
    rows, error = None, check_frame(topic, frame)
    if error is None:
        try:
            rows = read(msg)
        except ConversionError as exc:
            error = str(exc)
    return add(stamp, rows, error=error, clock_s=clock_s)


class PlannerNode:
    """Holds the rclpy node, its subscriptions/publishers, the recorder and the worker.

    Build with :meth:`create` (declares and validates parameters); :meth:`start` starts the
    worker; :meth:`stop` joins it.
    """

    def __init__(self, node, config: PlannerConfig, planner: FlightPlanner,
                 recorder=None, *, goal_tolerance_m: float = 0.0) -> None:
        self.node = node
        self.config = config
        self.planner = planner
        self.replanner = planner.replanner
        self.recorder = recorder
        self.goal_tolerance_m = goal_tolerance_m
        self.schedule = config.schedule(self.replanner.base)
        self.cond = threading.Condition()
        self._stop = threading.Event()
        self._worker: threading.Thread | None = None
        self.results: list[ReplanResult] = []
        self._deserialize = deserialize_message
        self._types = {t: message_class(T.TOPIC_TYPES[t]) for t in T.TOPIC_TYPES}
        self.pub_plan = node.create_publisher(self._types[T.PLAN], T.PLAN, T.qos_for(T.PLAN))
        self.pub_markers = node.create_publisher(self._types[T.MARKERS], T.MARKERS,
                                                 T.qos_for(T.MARKERS))
        self.pub_diag = node.create_publisher(self._types[T.DIAGNOSTICS], T.DIAGNOSTICS,
                                              T.qos_for(T.DIAGNOSTICS))
        self.refused: dict[str, int] = {}
        self.last_refusal: dict[str, str] = {}
        self._refusal_said: dict[str, float] = {}
        self.reached_goal: tuple[float, float] | None = None
        self._tracked = 0  # vessels in the last non-empty tracks planned on
        self.run_id = config.run_id or default_run_id(self.replanner.base.name)
        handlers = {topic: functools.partial(self._on_input, topic)
                    for topic in (T.ODOM, T.TRACKS, T.STATIC, T.GOAL)}
        if recorder is not None:
            handlers[T.CLOCK] = None
        self._subs = [self._raw_subscription(topic, handler) for topic, handler in
                      handlers.items()]

    # --- construction -----------------------------------------------------------------
    @classmethod
    def create(cls, node) -> PlannerNode:
        """Declare the parameters on ``node``, validate them, build the Replanner."""
        config = declare_config(node)
        base = config.load_scenario()
        planner = config.flight_planner(base)
        recorder = None
        if config.record:
            custom = {'usv_planner.config': json.dumps(asdict(config), allow_nan=True),
                      'usv_planner.scenario_yaml': Path(config.scenario).read_text(),
                      'usv_planner.code_fingerprint': code_fingerprint()}
            try:
                recorder = BagRecorder(config.record, custom_data=custom)
            except RecorderError as exc:
                raise ConfigError('record', config.record, str(exc)) from None
        try:
            return cls(node, config, planner, recorder,
                       goal_tolerance_m=config.goal_tolerance_m(base))
        except BaseException:  # a signal during start-up included: the bag is closed whole
            if recorder is not None:
                recorder.close()
            raise

    def _raw_subscription(self, topic: str, handler):
        cls = self._types[topic]
        qos = qos_for(topic)
        if topic in (T_ODOM, T_TRACKS):
            qos.depth = INPUT_DEPTH  # a plan holding the GIL (JIT) must not drop inputs
        type_name = TOPIC_TYPES[topic]
        clock = self.node.get_clock()

        def on_message(data: bytes) -> None:
            if self.recorder is not None:
                self.recorder.write(topic, type_name, data, clock.now().nanoseconds, qos=qos)
            if handler is not None:
                handler(self._deserialize(data, cls))

        return self.node.create_subscription(cls, topic, on_message, qos, raw=True)

    # --- input callbacks --------------------------------------------------------------
    def _on_input(self, topic: str, msg) -> None:
        clock_s = self.node.get_clock().now().nanoseconds * 1e-9
        with self.cond:
            why = feed(self.schedule, topic, msg, clock_s)
            self.cond.notify_all()
        if why is None:
            if topic == T.GOAL:
                goal = pose_stamped_to_goal(msg)
                self.node.get_logger().info(f'goal ({goal[0]:.1f}, {goal[1]:.1f}) received')
            return
        self._refuse(topic, _stamp_s(msg.header.stamp), why)

    def _refuse(self, topic: str, stamp_s: float, why: str) -> None:
        """Say (log and /diagnostics ERROR, at most once per second per topic) that a
        message was refused whole; the count is kept for the next replan's status."""
        self.refused[topic] = self.refused.get(topic, 0) + 1
        self.last_refusal[topic] = why
        wall = time.monotonic()
        if wall - self._refusal_said.get(topic, -math.inf) < REFUSAL_REPORT_S:
            return
        self._refusal_said[topic] = wall
        message = f'{topic} refused: {why}'
        kept = {T.TRACKS: '; planning on the last valid tracks',
                T.STATIC: '; planning on the last valid static obstacles',
                T.GOAL: '; the previous goal stays', T.ODOM: ''}.get(topic, '')
        self.node.get_logger().error(message + kept)
        values = {'topic': topic, 'stamp_s': stamp_s, 'refused': self.refused[topic],
                  T.RUN_ID_KEY: self.run_id}
        now = self.schedule.odom_mark if math.isfinite(self.schedule.odom_mark) else 0.0
        msg = make_diagnostic_array(name=DIAG_NAME, level='ERROR', message=message + kept,
                                    values=values, stamp=sec_to_stamp(max(now, 0.0)),
                                    hardware_id=self.node.get_fully_qualified_name())
        self.pub_diag.publish(msg)
        self._write(DIAGNOSTICS, msg)

    # --- worker -----------------------------------------------------------------------
    def start(self) -> None:
        self._worker = threading.Thread(target=self._run, name='planner', daemon=True)
        self._worker.start()

    def stop(self) -> None:
        self._stop.set()
        with self.cond:
            self.cond.notify_all()
        if self._worker is not None:
            self._worker.join(timeout=5.0)  # a running kernel cannot be interrupted

    def _run(self) -> None:
        log = self.node.get_logger()
        try:
            dt = self.replanner.warmup()
            log.info(f'JIT warm-up done in {dt:.2f} s ({self.config.algorithm})')
        except Exception as exc:  # noqa: BLE001 -- report, keep the node alive
            log.error(f'JIT warm-up failed: {exc}')
        while not self._stop.is_set():
            with self.cond:
                job = self.schedule.next_job()
                if job is None and self.schedule.waiting_for_tracks():
                    log.warning('waiting for /obstacles/tracks newer than the replan time '
                                f'{self.schedule.next_k * self.config.replan_period:.2f} s',
                                throttle_duration_sec=5.0)
                if job is None:
                    self.cond.wait(timeout=0.2)
                    continue
            k, inp = job
            try:
                self._replan(k, inp)
            except Exception as exc:  # noqa: BLE001
                if self._stop.is_set() or not self.node.context.ok():
                    return
                log.error(f'replan {k} failed: {type(exc).__name__}: {exc}')

    def _replan(self, k: int, inp: dict) -> None:
        goal = inp['goal']
        if goal is None:
            self._publish_diag(None, k, inp, level='WARN',
                               message='waiting for a goal (/goal_pose or goal_x/goal_y)')
            return
        if goal != self.reached_goal:
            d = math.hypot(inp['state'][0] - goal[0], inp['state'][1] - goal[1])
            if d <= self.goal_tolerance_m:
                self.reached_goal = goal
                self.node.get_logger().info(
                    f'goal ({goal[0]:.1f}, {goal[1]:.1f}) reached ({d:.1f} m from it at '
                    f'{inp["now_s"]:.1f} s); no more replans until a new goal')
        if goal == self.reached_goal:
            self._publish_diag(None, k, inp, level='OK',
                               message='goal reached; waiting for a new goal')
            return
        faults = self._input_faults(inp)
        missing = None
        if inp['tracks_refused'] and inp['tracks'] is None:
            missing = f'no valid {T.TRACKS} yet'
        elif (inp['static_refused'] and inp['static'] is None
              and not self.config.use_scenario_obstacles):
            missing = f'no valid {T.STATIC} yet'
        if missing is not None:
            message = f'cannot plan: {missing} ({"; ".join(faults)})'
            self.node.get_logger().error(f'replan {k} at {inp["now_s"]:.2f} s: {message}',
                                         throttle_duration_sec=5.0)
            self._publish_diag(None, k, inp, level='ERROR', message=message)
            return
        tracks, notes = self._tracks_for(inp)
        flight = self.planner.replan(inp['now_s'], inp['state'], tracks, inp['static'],
                                     inp['goal'], tracks_stamp_s=inp['tracks_stamp_s'], index=k)
        result = flight.result
        self.results.append(result)
        if len(self.results) > 100:
            del self.results[:50]
        if flight.ok:
            if not flight.kept:
                self._publish_plan(flight, inp['now_s'])
                self._publish_markers(result)
            level = 'WARN' if result.warnings and not flight.kept else 'OK'
            message = ('plan in force kept' if flight.kept else
                       'plan published' + (': ' + '; '.join(result.warnings)
                                           if result.warnings else ''))
        else:
            level, message = 'ERROR', f'cannot plan: {result.error}'
            if result.warnings:
                message += ' (' + '; '.join(result.warnings) + ')'
            self.node.get_logger().error(f'replan {k} at {inp["now_s"]:.2f} s: {message}',
                                         throttle_duration_sec=5.0)
        if notes:
            if level == 'OK':
                level = 'WARN'
            message += ' (' + '; '.join(notes) + ')'
        if faults:
            level = 'ERROR'
            message += ' (' + '; '.join(faults) + ')'
        self._publish_diag(result, k, inp, level=level, message=message, flight=flight)

    def _tracks_for(self, inp: dict) -> tuple[np.ndarray | None, list[str]]:
        """The tracks a replan plans on and what it says about them (WARN): an empty set
        after vessels were tracked; the vessels beyond ``max_tracks`` left out (the nearest by
        time to CPA stay). Tracks past ``track_expiry`` are not planned on (a fault of
        :meth:`_input_faults`)."""
        tracks, notes = inp['tracks'], []
        stamp = inp['tracks_stamp_s']
        if tracks is not None and stamp is not None and \
                inp['now_s'] - stamp > self.config.track_expiry:
            return None, notes
        if tracks is not None and len(tracks) == 0 and self._tracked:
            notes.append(f'{T.TRACKS} is empty after {self._tracked} vessel(s) were tracked')
        elif tracks is not None and len(tracks):
            self._tracked = len(tracks)
        if tracks is not None and len(tracks) > self.config.max_tracks:
            n = len(tracks)
            tracks = nearest_tracks(tracks, inp['state'], self.config.max_tracks)
            notes.append(f'planned on the {len(tracks)} of {n} vessels nearest by time to CPA '
                         f'(max_tracks {self.config.max_tracks})')
        return tracks, notes

    def _input_faults(self, inp: dict) -> list[str]:
        """What is wrong with the inputs a replan runs on (each makes its status ERROR)."""
        faults = []
        for topic, key, what in ((T.TRACKS, 'tracks', 'tracks'),
                                 (T.STATIC, 'static', 'static obstacles')):
            if inp[f'{key}_refused']:
                faults.append(f'the newest {topic} was refused '
                              f'({self.last_refusal.get(topic, "")}); '
                              + ('none valid before it' if inp[key] is None else
                                 f'planning on the last valid {what}'))
        stamp = inp['tracks_stamp_s']
        if stamp is not None and inp['now_s'] - stamp > self.config.track_expiry:
            faults.append(f'tracks expired: the last valid set is {inp["now_s"] - stamp:.1f} s '
                          f'old (track_expiry {self.config.track_expiry:g} s); planned without '
                          'vessels')
        elif stamp is not None and inp['now_s'] - stamp > self.config.max_input_age:
            faults.append(f'tracks stale: the last valid set is {inp["now_s"] - stamp:.1f} s '
                          f'old (max_input_age {self.config.max_input_age:g} s)')
        return faults

    # --- output -----------------------------------------------------------------------
    def _write(self, topic: str, msg) -> None:
        if self.recorder is not None:
            self.recorder.write_msg(topic, msg, self.node.get_clock().now().nanoseconds)

    def _publish_plan(self, flight: Flight, now_s: float) -> None:
        msg = array_to_path(flight.path, stamp=sec_to_stamp(now_s))
        self.pub_plan.publish(msg)
        self._write(PLAN, msg)

    def _publish_markers(self, result: ReplanResult) -> None:
        sc = result.inputs_scenario or result.scenario  # the real margins, not escape ones
        if sc is None:
            return
        stamp = sec_to_stamp(result.now_s)
        out = MarkerArray()
        markers = [delete_all_marker(stamp=stamp)]
        markers += static_obstacle_markers(sc.static_obstacles, stamp=stamp).markers
        if sc.vessels:
            horizon = float(result.path[-1, 0] - result.path[0, 0]) if len(result.path) else 0.0
            ts = np.linspace(0.0, max(horizon, 1.0), 12)
            lines = [np.column_stack([v.x + v.speed * math.cos(v.heading) * ts,
                                      v.y + v.speed * math.sin(v.heading) * ts])
                     for v in sc.vessels]
            markers += track_markers(lines, stamp=stamp).markers
            d = sc.ship_domain
            axes = [domain_axes(v.speed, v.length, v.beam, d) for v in sc.vessels]
            markers += ship_domain_markers(
                [(v.x, v.y) for v in sc.vessels], [v.heading for v in sc.vessels], axes,
                stamp=stamp, zone_scales=(1.0, d.blue_scale, d.green_scale)).markers
        out.markers = markers
        self.pub_markers.publish(out)
        self._write(MARKERS, out)

    def _publish_diag(self, result: ReplanResult | None, k: int, inp: dict, *, level: str,
                      message: str, flight: Flight | None = None) -> None:
        values: dict[str, object] = {
            'algorithm': self.config.algorithm, 'replan_index': k, 'replan_time_s': inp['t_k'],
            'plan_start_s': inp['now_s'], 'seed': self.config.seed + k,
            # whether this replan published /plan (stamped plan_start_s): a simulator in
            # lockstep holds its clock until that plan has arrived
            'published': flight is not None and flight.ok and not flight.kept,
        }
        if result is not None:
            values.update({
                'iterations': result.iterations, 'runtime_s': result.runtime_s,
                'feasible': result.feasible, 'objective': result.objective,
                **{key: result.terms.get(key, _NAN) for key in
                   ('energy_J', 'travel_time_s', 'sum_PiCi', 'delta_teta', 'distance_m',
                    'stop_time_s')},
                'poses': len(result.path), 'tracks': result.n_tracks,
                'tracks_received': (0 if inp['tracks'] is None else len(inp['tracks'])),
                'dropped_tracks': result.n_dropped_tracks, 'warm_path': result.warm_path,
                'warm_path_feasible': result.warm_path_feasible, 'escape': result.escape,
            })
        if flight is not None:
            values.update({'kept': flight.kept, 'committed': flight.committed,
                           'corners_kept': flight.corners_kept,
                           'deviation_m': flight.deviation_m,
                           'published_poses': len(flight.path),
                           # the COLREG role of each vessel in this replan: "1:head_on 3:..."
                           'colreg_roles': (flight.roles.describe() if flight.roles
                                            else '')})
            if result.error:
                values['error'] = result.error
        values[T.RUN_ID_KEY] = self.run_id
        msg = make_diagnostic_array(name=DIAG_NAME, level=level, message=message, values=values,
                                    stamp=sec_to_stamp(inp['now_s']),
                                    hardware_id=self.node.get_fully_qualified_name())
        self.pub_diag.publish(msg)
        self._write(DIAGNOSTICS, msg)


def default_run_id(scenario_name: str) -> str:
    """``<scenario name>:<start time, UTC>:<pid>``: what tells this run's reports from those
    of another planner on the same domain."""
    stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    return f'{scenario_name}:{stamp}:{os.getpid()}'


def resolve_scenario_path(path: str) -> str:
    """``path`` as given if it exists, else relative to this package's ``config/`` parent
    (so ``config/workspace1.yaml`` works from any directory), else unchanged."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return str(p)
    for base in (_PKG_CONFIG.parent, _PKG_CONFIG):
        if (base / p).exists():
            return str(base / p)
    return path


def declare_config(node) -> PlannerConfig:
    """Declare every parameter of :data:`PARAMETERS` once (type, default, description,
    range) and return the validated :class:`PlannerConfig` (raises ConfigError)."""
    values = declare_parameters(node, PARAMETERS)
    values['scenario'] = resolve_scenario_path(values['scenario'])
    return PlannerConfig.from_values(values)


def main(argv: list[str] | None = None) -> int:
    """Console script ``planner_node``; returns the exit code (2 on a bad parameter)."""
    try:
        init_rclpy(argv)
    except ConfigError as exc:
        print(f'{NODE_NAME}: {exc}', file=sys.stderr)
        return 2
    planner: PlannerNode | None = None
    node = None
    try:
        try:
            rclpy.get_global_executor()  # now, while the context is valid (spin.py)
            node = rclpy.create_node(NODE_NAME)
            planner = PlannerNode.create(node)
        except ConfigError as exc:
            print(f'{NODE_NAME}: {exc}', file=sys.stderr)
            return 2
        except (KeyboardInterrupt, ExternalShutdownException, RCLError):
            if rclpy.ok():
                raise
            print(f'{NODE_NAME}: stopped during start-up', file=sys.stderr)
            return 0  # SIGINT/SIGTERM before the first spin: a clean stop, not a traceback
        cfg = planner.config
        try:
            node.get_logger().info(
                f'{cfg.algorithm}, {cfg.iterations} iterations per replan every '
                f'{cfg.replan_period} s, seed {cfg.seed}, scenario {cfg.scenario}'
                + (f', recording to {cfg.record}' if cfg.record else ''))
            planner.start()
            spin_until_shutdown(node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass  # a signal between start-up and the first spin
        return 0
    finally:
        if planner is not None:
            planner.stop()
            if planner.recorder is not None:
                planner.recorder.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
