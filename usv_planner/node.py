"""``planner_node``: the ROS 2 adapter around :class:`usv_planner.flight.FlightPlanner`.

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

import functools
import json
import math
import os
import sys
import threading
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from usv_interfaces_py import cdr
from usv_interfaces_py import lockstep as LS
from usv_interfaces_py import topics as T
from usv_interfaces_py.bag import message_class
from usv_interfaces_py.convert import (array_to_path, cloud_to_static, cloud_to_tracks,
                                       delete_all_marker, make_diagnostic_array, odom_to_array,
                                       pose_stamped_to_goal, sec_to_stamp, ship_domain_markers,
                                       stamp_to_sec, static_obstacle_markers, track_markers)
from usv_interfaces_py.domain import domain_axes
from usv_interfaces_py.errors import ConversionError, RecorderError
from usv_interfaces_py.params import ConfigError, declare_parameters, init_rclpy
from usv_interfaces_py.plausibility import check_frame, nearest_tracks
from usv_interfaces_py.recording import BagRecorder
from usv_interfaces_py.spin import node_executor, spin_until_shutdown
from usv_interfaces_py.topics import (DIAGNOSTICS, MARKERS, PLAN, TOPIC_TYPES, publisher_qos,
                                      qos_for)

from .config import PlannerConfig, resolve_scenario_path
from .fingerprint import config_fingerprint
from .flight import Flight, FlightPlanner
from .parameters import PARAMETERS
from .replanner import ReplanResult
from .schedule import ReplanSchedule

__all__ = ['PlannerConfig', 'PlannerNode', 'ConfigError', 'main', 'PARAMETERS', 'feed',
           'feed_values',
           'resolve_scenario_path']

NODE_NAME = 'planner_node'
DIAG_NAME = T.PLANNER_STATUS
_NAN = float('nan')
INPUT_DEPTH = 200  # subscription depth of /usv/odom and /obstacles/tracks
REFUSAL_REPORT_S = 1.0  # [s wall] at most one log line and ERROR status per topic per second
T_ODOM, T_TRACKS = '/usv/odom', '/obstacles/tracks'


def feed(schedule: ReplanSchedule, topic: str, msg, clock_s: float | None = None) -> str | None:
    """Give one input message to the schedule, as the node does (replay does the same, so
    that it refuses what the node refused); ``clock_s`` is the receiver's clock [s] (None:
    none to judge stamps by). Returns why it was refused whole, or None."""
    try:
        stamp = stamp_to_sec(msg.header.stamp)
        frame = msg.header.frame_id
        if topic == T.GOAL:
            return schedule.add_goal(stamp, pose_stamped_to_goal(msg), frame_id=frame,
                                     clock_s=clock_s)
        if topic == T.ODOM:
            return check_frame(topic, frame) or feed_values(schedule, topic, stamp, frame,
                                                            odom_to_array(msg), clock_s)
    except ConversionError as exc:
        return str(exc)
    read = cloud_to_tracks if topic == T.TRACKS else cloud_to_static
    # a cloud in another frame is refused whole like an unreadable one: the topic has spoken
    rows, error = None, check_frame(topic, frame)
    if error is None:
        try:
            rows = read(msg)
        except ConversionError as exc:
            error = str(exc)
    return feed_values(schedule, topic, stamp, frame, rows, clock_s, error=error)


def feed_values(schedule: ReplanSchedule, topic: str, stamp_s: float, frame_id: str, values,
                clock_s: float | None = None, *, error: str | None = None) -> str | None:
    """:func:`feed` of a message already read: the odometry's state or a cloud's rows
    (None with ``error``: unreadable) stamped ``stamp_s`` [s] in ``frame_id`` (the node's
    fast path, ``usv_interfaces_py.cdr.decode_odom``/``decode_cloud``, comes in here)."""
    frame_error = check_frame(topic, frame_id)
    if topic == T.ODOM:
        return frame_error or schedule.add_odom(stamp_s, values, clock_s=clock_s)
    add = schedule.add_tracks if topic == T.TRACKS else schedule.add_static
    if frame_error is not None:
        values, error = None, frame_error
    return add(stamp_s, values, error=error, clock_s=clock_s)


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
        # transient-local history (T.HISTORY_TOPICS): a live bridge matched late still gets
        # the first reports; the nodes' own volatile subscriptions get none
        self.pub_markers = node.create_publisher(self._types[T.MARKERS], T.MARKERS,
                                                 T.publisher_qos(T.MARKERS))
        self.pub_diag = node.create_publisher(self._types[T.DIAGNOSTICS], T.DIAGNOSTICS,
                                              T.publisher_qos(T.DIAGNOSTICS))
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
                      'usv_planner.output_fingerprint': config_fingerprint(config, base)}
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
        offered = publisher_qos(topic)  # the bag's offered QoS: the publishers' (rosbag2's)

        # the simulator's odometry and tracks read straight from their bytes (cdr.py: the
        # same values; any other layout goes through deserialize_message and convert)
        fast = {T_ODOM: cdr.decode_odom, T_TRACKS: cdr.decode_tracks}.get(topic)

        def on_message(data: bytes) -> None:
            now_ns = clock.now().nanoseconds
            if self.recorder is not None:
                self.recorder.write(topic, type_name, data, now_ns, qos=offered)
            if handler is None:
                return
            read = fast(data) if fast is not None else None
            if read is not None:
                self._on_values(topic, *read, clock_s=now_ns * 1e-9)
            else:
                handler(self._deserialize(data, cls))

        return self.node.create_subscription(cls, topic, on_message, qos, raw=True)

    # --- input callbacks --------------------------------------------------------------
    def _on_input(self, topic: str, msg) -> None:
        clock_s = self.node.get_clock().now().nanoseconds * 1e-9
        with self.cond:
            why = feed(self.schedule, topic, msg, clock_s)
            if self.schedule.job_ready():  # (the worker also looks every 0.2 s)
                self.cond.notify_all()
        if why is None:
            if topic == T.GOAL:
                goal = pose_stamped_to_goal(msg)
                self.node.get_logger().info(f'goal ({goal[0]:.1f}, {goal[1]:.1f}) received')
            return
        self._refuse(topic, stamp_to_sec(msg.header.stamp), why)

    def _on_values(self, topic: str, stamp_s: float, frame_id: str, values, *,
                   clock_s: float) -> None:
        """:meth:`_on_input` of an odometry or tracks message read by the fast path, received
        at ``clock_s`` [s] of the node's clock."""
        with self.cond:
            why = feed_values(self.schedule, topic, stamp_s, frame_id, values, clock_s)
            if self.schedule.job_ready():
                self.cond.notify_all()
        if why is not None:
            self._refuse(topic, stamp_s, why)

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
        except Exception as exc:  # any fault: report it, keep the node alive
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
            except Exception as exc:  # a replan that fails is logged; the worker goes on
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
            'algorithm': self.config.algorithm, LS.REPLAN_INDEX: k, LS.REPLAN_TIME_S: inp['t_k'],
            LS.PLAN_START_S: inp['now_s'], 'seed': self.config.seed + k,
            # whether this replan published /plan (stamped plan_start_s): a simulator in
            # lockstep holds its clock until that plan has arrived
            LS.PUBLISHED: flight is not None and flight.ok and not flight.kept,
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
            values.update({'outcome': flight.outcome, 'kept': flight.kept,
                           'committed': flight.committed,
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
            node_executor()  # now, while the context is valid (spin.py)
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
