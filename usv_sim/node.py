"""``simulator_node``: CyberShip II following ``/plan`` among vessel traffic, over ROS 2.

A thin adapter (STYLE.md) around :class:`usv_sim.simulation.Simulation`: parameters become a
frozen :class:`usv_sim.node_config.SimulatorConfig`, messages become arrays in
:mod:`usv_interfaces_py.convert`, and a dedicated thread steps the simulation while the
executor serves the ``/plan`` subscription.

Time. The node is the clock source: it does not use ``use_sim_time`` and publishes
``/clock`` (best effort, depth 1) at the publish rate, not after every step: the steps between
two publish times (``publish_rate``, the 1 Hz diagnostics, the goal, the time limit) run in one
:meth:`Simulation.advance` call, and ``/clock`` then jumps by their sum (its resolution is
one publish period, 0.1 s at 10 Hz; a node with ``use_sim_time`` is woken that often, not
20 times per sim second). Paced at ``real_time_factor`` sim seconds per wall second (0,
negative or inf: as fast as possible), one publish period at a time. Up to 0.25 s of wall-time
lag is caught up by stepping without sleeping; after a longer stall the pace resumes from
there (no burst). Every stamp it publishes, and every bag timestamp it writes, is sim time.

Topics (SPEC §4; QoS from :func:`usv_interfaces_py.topics.publisher_qos` and ``qos_for``):

* publishes ``/clock`` (at each publish time), ``/usv/odom`` (map -> base_link, body velocities),
  ``/obstacles/tracks`` (one point per vessel, with the tracker noise) and ``/usv/power``
  (``[power_W, energy_J]``) at ``publish_rate`` [Hz sim], ``/obstacles/static`` once at start
  (transient local), ``/diagnostics`` at 1 Hz sim, ``/scene/markers`` every ``scene_period``
  [s sim] and at the end (the islands and margins, hulls, true domains, plan in force and
  flown track: usv_interfaces_py.markers.Scene);
* subscribes ``/plan`` (transient local: a plan published before the node started still
  arrives). Pose stamps are absolute sim times, the simulation's plan time base: the
  guidance takes each segment's speed from its length over its stamp difference and waits
  at a stop until the next stamp. A plan that is empty, not in ``map``, has NaN/inf, stamps
  going back in time, or a segment that moves in zero time is refused with a throttled
  warning naming the fault; so is a plan the ship cannot fly (:meth:`Simulation.check_flyable`:
  a pose more than two USV lengths off the map, a speed beyond the top speed, a plan stamped
  or ending more than ``plan_max_age`` before the sim time); the last good plan stays in
  force. A plan received mid-run is
  applied before the next step.

Readiness (SPEC §7): the clock, the traffic and the USV are held at the start until the first
plan arrives or the planner reports on ``/diagnostics`` (for at most ``wait_for_plan`` wall
seconds), so a cold JIT compile in the planner changes no outcome; after that the USV stays
frozen at its start state (:meth:`Simulation.hold`) until the first plan, the clock and the
traffic running.

Lockstep (``lockstep_period`` > 0, the planner's ``replan_period``; ``usv_demo`` sets it):
after publishing the inputs of replan k (the first state stamped after ``k * period``) the
clock holds until the planner reports replan k on /diagnostics (``replan_index``, and
``published``/``plan_start_s``: then until that plan has arrived), for at most
``lockstep_timeout`` wall seconds. A plan then takes effect at the sim time it was planned
for, however long the replan took in wall time or however loaded the machine is, as in
``bench/bench_closed_loop.py``; without it a plan arrives the replan's wall time x
``real_time_factor`` late. The summary gets ``lockstep``: holds, their wall time, timeouts.

Recording: with ``record`` set, every message published and every ``/plan`` received (its
raw CDR bytes) goes to an MCAP rosbag2 bag, closed on SIGINT/SIGTERM and at the finish.
At the finish (goal reached or ``time_limit``) the summary JSON is written (the Simulation's
summary plus ``end_reason``, ``sim_time_s`` and ``first_plan_s``; times are absolute sim
time, so ``travel_time_s`` includes any wait for the first plan); with ``exit_on_finish``
the node exits 0.

Run: ``python -m usv_sim.node --ros-args --params-file config/simulator.yaml``. Exit codes:
0 finished or stopped by a signal, 1 internal error, 2 bad parameter/scenario/bag path.
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path as PathMsg
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from usv_interfaces_py import cdr
from usv_interfaces_py import convert as cv
from usv_interfaces_py import topics as tp
from usv_interfaces_py.convert import path_to_array
from usv_interfaces_py.diagnostics import DiagnosticLevel
from usv_interfaces_py.errors import RecorderError
from usv_interfaces_py.lockstep import (AFTER_EPS_S, first_replan_after, is_after,
                                        replan_report)
from usv_interfaces_py.markers import Scene
from usv_interfaces_py.recording import BagRecorder, msg_type_name
from usv_interfaces_py.spin import node_executor, spin_until_shutdown
from usv_interfaces_py.topics import (BASE_FRAME, CLOCK, DIAGNOSTICS, MAP_FRAME, ODOM, PLAN,
                                      POWER, STATIC, TRACKS)
from usv_interfaces_py.params import (ConfigError, declare_parameters, init_rclpy,
                                      resolve_config_file)
from usv_interfaces_py.scenario import ScenarioError, load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params

from .manoeuvring import check_grid_suits_vessel
from .node_config import PARAMETERS, SimulatorConfig
from .simulation import PlanError, Simulation, validate_plan
from .traffic import with_traffic

__all__ = ['SimulatorNode', 'main', 'plan_rows_from_path', 'ZONE_NAMES']

NODE_NAME = 'simulator_node'
ZONE_NAMES = ('white', 'green', 'blue', 'red')
WARN_THROTTLE_S = 5.0  # [s wall] between repeated plan warnings
DIAGNOSTIC_RATE = 1.0  # [Hz sim]
_PLANNER_STATUS_BYTES = tp.PLANNER_STATUS.encode()
TRACK_SPACING_M = 20.0  # [m] between the flown track's points on /scene/markers
TRACK_MAX_POINTS = 1000  # beyond this the track keeps every other point
_MAX_SLEEP_S = 0.05  # [s wall] longest sleep of the paced loop (keeps shutdown prompt)
_MAX_LAG_S = 0.25  # [s wall] a paced loop further behind than this does not catch up


class StartupError(Exception):
    """A one-line, user-fixable reason the node cannot start (exit code 2)."""


# --- plan checking (pure: nav_msgs/Path -> rows) ---------------------------------------
def plan_rows_from_path(msg: Any) -> np.ndarray:
    """``nav_msgs/Path`` -> validated rows (t [s sim], x, y [m], heading [rad], speed [m/s]).

    Raises:
        PlanError: naming what is wrong (frame, emptiness, NaN/inf, time order, zero-time
            segments).
    """
    frame = msg.header.frame_id
    if frame not in ('', MAP_FRAME):
        raise PlanError(f"plan frame_id is {frame!r}: must be '{MAP_FRAME}' (no TF here)")
    for i, ps in enumerate(msg.poses):
        if ps.header.frame_id not in ('', MAP_FRAME):
            raise PlanError(f"plan pose {i} frame_id is {ps.header.frame_id!r}: must be "
                            f"'{MAP_FRAME}'")
    rows = path_to_array(msg)
    if rows.shape[0] == 0:
        raise PlanError('plan is empty: need at least one pose')
    bad = ~np.isfinite(rows[:, :4])
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise PlanError(f'plan pose {i} {("t", "x", "y", "heading")[j]} = {rows[i, j]!r}: '
                        'must be finite')
    dt = np.diff(rows[:, 0])
    back = np.nonzero(dt < 0)[0]
    if len(back):
        i = int(back[0]) + 1
        raise PlanError(f'plan pose {i} stamp {rows[i, 0]:.3f} s is before pose {i - 1} '
                        f'stamp {rows[i - 1, 0]:.3f} s: stamps must not go back in time')
    jump = np.nonzero(~np.isfinite(rows[1:, 4]))[0]
    if len(jump):
        i = int(jump[0]) + 1
        d = math.hypot(rows[i, 1] - rows[i - 1, 1], rows[i, 2] - rows[i - 1, 2])
        raise PlanError(f'plan pose {i} is {d:.2f} m from pose {i - 1} with the same stamp '
                        f'{rows[i, 0]:.3f} s: each pose needs its planned arrival time')
    return validate_plan(rows)


# --- the node ----------------------------------------------------------------------------
class SimulatorNode(Node):
    """The simulator node. ``SimulatorNode()`` declares the parameters (:func:`declare_config`
    may raise :class:`ConfigError`); :meth:`setup` then wires a built :class:`Simulation`."""

    def __init__(self, *, context=None, node_name: str = NODE_NAME):
        super().__init__(node_name, context=context)
        self.config = declare_config(self)

    def setup(self, sim: Simulation, recorder=None) -> None:
        """Create publishers, the /plan subscription and the simulation thread."""
        self.sim = sim
        self.recorder = recorder
        self._lock = threading.Lock()
        self._pending_plan: np.ndarray | None = None
        self._have_plan = False
        self._plans_received = 0
        self._plans_rejected = 0
        self._last_rejection = ''
        self._stop = threading.Event()
        self.done = threading.Event()
        self.finish_reason: str | None = None
        self.error: BaseException | None = None
        self.summary_written = False
        self.first_plan_s: float | None = None  # sim time the first plan took effect [s]
        self._sim_ns = 0
        self._wall_start: float | None = None
        self._wall_end: float | None = None
        self._pubs: dict[str, Any] = {}
        self._qos: dict[str, Any] = {}
        for topic, cls in ((tp.CLOCK, Clock), (tp.ODOM, Odometry), (tp.TRACKS, PointCloud2),
                           (tp.STATIC, PointCloud2), (tp.POWER, Float64MultiArray),
                           (tp.DIAGNOSTICS, DiagnosticArray), (tp.SCENE, MarkerArray)):
            # what the publisher offers (transient-local history on the live view's topics)
            # is what the bag records as the offered QoS
            self._qos[topic] = tp.publisher_qos(topic)
            self._pubs[topic] = self.create_publisher(cls, topic, self._qos[topic])
        self._qos[tp.PLAN] = tp.qos_for(tp.PLAN)
        self._path_cls = PathMsg
        # /scene/markers: the flown track (a point each TRACK_SPACING_M) and the next time due
        self._track: list[tuple[float, float]] = []
        self._next_scene_s = -math.inf
        self._scene: Scene | None = None
        # one raw subscription: the bag holds exactly the bytes the simulation acted on
        self._plan_sub = self.create_subscription(PathMsg, tp.PLAN, self._on_plan,
                                                  self._qos[tp.PLAN], raw=True)
        self._planner_reported = threading.Event()
        # lockstep (lockstep_period > 0): the planner's latest report (replan index, whether
        # it published a plan, that plan's start stamp), the stamp of the latest /plan
        # received, the next replan to hold for, and what the holds cost
        self._report: tuple[int, bool, float] = (-1, False, 0.0)
        self._last_plan_stamp = -math.inf  # of the latest plan that passed check_flyable
        self._refused_plan_stamp = -math.inf
        self._replan_event = threading.Event()
        self._lock_k: int | None = None
        self.lockstep_holds = 0
        self.lockstep_hold_wall_s = 0.0
        self.lockstep_timeouts = 0
        # raw: the node hears its own 1 Hz diagnostics too, and only the planner's are read
        self._diag_sub = self.create_subscription(DiagnosticArray, tp.DIAGNOSTICS,
                                                  self._on_diagnostics_bytes, 10, raw=True)
        self._thread = threading.Thread(target=self._run_guarded, name='simulation',
                                        daemon=True)

    # -- plan (executor thread) -------------------------------------------------------
    def _on_plan(self, data: bytes) -> None:
        if self.recorder is not None:
            self.recorder.write(PLAN, 'nav_msgs/msg/Path', data, self._sim_ns,
                                qos=self._qos[PLAN])
        self._plans_received += 1
        stamp_s = None
        try:
            msg = deserialize_message(data, self._path_cls)
            stamp_s = cv.stamp_to_sec(msg.header.stamp)
            rows = plan_rows_from_path(msg)
            self.sim.check_flyable(rows, stamp_s=stamp_s, max_age_s=self.config.plan_max_age)
        except PlanError as exc:
            self._plans_rejected += 1
            self._last_rejection = str(exc)
            self.get_logger().warning(f'plan refused, keeping the last good plan: {exc}',
                                      throttle_duration_sec=WARN_THROTTLE_S)
            if stamp_s is not None:  # the planner's plan arrived (and was refused): no hold
                with self._lock:
                    self._refused_plan_stamp = stamp_s
                self._replan_event.set()
            return
        with self._lock:  # the stamp of a plan that passed, not of any plan
            self._pending_plan = rows
            self._last_plan_stamp = stamp_s
        self._replan_event.set()

    def _on_diagnostics_bytes(self, data: bytes) -> None:
        """Deserialise only an array that can hold the planner's status (its name is in the
        bytes): the node's own diagnostics are skipped unread."""
        if _PLANNER_STATUS_BYTES in data:
            self._on_diagnostics(deserialize_message(data, DiagnosticArray))

    def _on_diagnostics(self, msg) -> None:
        run_id = self.config.run_id
        for status in msg.status:
            if status.name != tp.PLANNER_STATUS:
                continue
            if run_id and _status_value(status, tp.RUN_ID_KEY) != run_id:
                continue  # another run's planner (an orphan on this domain): not ours
            self._planner_reported.set()
            report = _replan_report(status)
            if report is not None:
                with self._lock:
                    if report[0] >= self._report[0]:
                        self._report = report
                self._replan_event.set()

    def _take_plan(self) -> None:
        with self._lock:
            rows, self._pending_plan = self._pending_plan, None
        if rows is None:
            return
        try:
            self.sim.set_plan(rows)
        except PlanError as exc:  # already validated; kept for safety
            self._plans_rejected += 1
            self._last_rejection = str(exc)
            self.get_logger().warning(f'plan refused: {exc}',
                                      throttle_duration_sec=WARN_THROTTLE_S)
            return
        if not self._have_plan:
            self.first_plan_s = self.sim.time
            self.get_logger().info(f'first plan at t = {self.sim.time:.2f} s: '
                                   f'{rows.shape[0]} poses, ends at t = {rows[-1, 0]:.1f} s')
        self._have_plan = True

    # -- publishing (simulation thread) --------------------------------------------------
    def _publish(self, topic: str, msg: Any) -> None:
        if self.recorder is None:
            self._pubs[topic].publish(msg)
            return
        data = serialize_message(msg)  # serialise once: the same bytes go out and to the bag
        self._pubs[topic].publish(data)
        self.recorder.write(topic, msg_type_name(msg), data, self._sim_ns,
                            qos=self._qos[topic])

    def _publish_cdr(self, topic: str, data: bytes) -> None:
        """Publish (and record) a message already in CDR bytes (:mod:`usv_interfaces_py.cdr`,
        the per-tick messages: no rclpy message object is built)."""
        self._pubs[topic].publish(data)
        if self.recorder is not None:
            self.recorder.write(topic, tp.TOPIC_TYPES[topic], data, self._sim_ns,
                                qos=self._qos[topic])

    def _publish_clock(self) -> None:
        self._publish_cdr(CLOCK, cdr.clock_cdr(self._sim_ns))

    def _publish_static(self) -> None:
        self._publish(STATIC, cv.static_to_cloud(self.sim.scenario.static_obstacles,
                                                 cv.ns_to_stamp(self._sim_ns)))

    def _publish_state(self, holding: bool) -> None:
        sim = self.sim
        t_ns = self._sim_ns
        state = np.concatenate([sim.pose, sim.body_velocity])
        self._publish_cdr(ODOM, cdr.odom_cdr(state, t_ns, frame_id=MAP_FRAME,
                                             child_frame_id=BASE_FRAME))
        self._publish_cdr(TRACKS, cdr.tracks_cdr(sim.planner_tracks(), t_ns, frame_id=MAP_FRAME))
        self._publish_cdr(POWER, cdr.power_cdr(0.0 if holding else sim.power_W, sim.energy_J))
        self._scene_tick()

    def _scene_tick(self, force: bool = False) -> None:
        """Extend the flown track; publish ``/scene/markers`` when ``scene_period`` is due
        (or ``force``): the true states now (usv_interfaces_py.markers.Scene)."""
        sim, period = self.sim, self.config.scene_period
        x, y, _ = sim.pose
        if not self._track or math.hypot(x - self._track[-1][0],
                                         y - self._track[-1][1]) >= TRACK_SPACING_M:
            self._track.append((float(x), float(y)))
            if len(self._track) > TRACK_MAX_POINTS:  # a long run: keep every other point
                self._track = self._track[::2] + ([self._track[-1]] if len(self._track) % 2
                                                  == 0 else [])
        if period <= 0 or (sim.time < self._next_scene_s - 1e-9 and not force):
            return
        self._next_scene_s = (math.floor(sim.time / period + 1e-9) + 1) * period
        if self._scene is None:  # the islands' markers, built once
            p = sim.params
            self._scene = Scene(
                islands=sim.scenario.static_obstacles,
                safety_distance=sim.scenario.ship_domain.usv_safety_distance,
                usv_size=(p.length * p.scale_lambda, p.beam * p.scale_lambda),
                domain=sim.scenario.ship_domain)
        plan = sim.plan
        self._publish(tp.SCENE, self._scene.markers(
            stamp=cv.ns_to_stamp(self._sim_ns), usv_pose=sim.pose, vessels=sim.vessels(),
            plan_xy=plan[:, 1:3] if plan is not None else (),
            track_xy=self._track + [(float(x), float(y))]))

    def _publish_diagnostics(self, holding: bool) -> None:
        sim = self.sim
        enc = sim.encounters
        x, y = sim.pose[:2]
        goal_d = math.hypot(sim.scenario.goal[0] - x, sim.scenario.goal[1] - y)
        zones = {vid: ZONE_NAMES[z] for vid, z in enc.zone.items()}
        values: dict[str, object] = {
            'sim_time_s': sim.time,
            'energy_J': sim.energy_J,
            'power_W': 0.0 if holding else sim.power_W,
            'sum_PiCi': enc.sum_PiCi,
            'goal_distance_m': goal_d,
            'reached_goal': enc.reached_goal,
            'red_zone_entries': enc.red_zone_entries,
            'static_contacts': enc.static_contacts,
            'collisions': enc.collisions,
            'groundings': enc.groundings,
            'margin_intrusions': enc.margin_intrusions,
            'plan': 'holding for the first plan' if holding else
                    ('following' if self._have_plan else 'none: stopping'),
            'plans_received': self._plans_received,
            'plans_rejected': self._plans_rejected,
            'real_time_factor': self.achieved_real_time_factor(),
        }
        values.update({f'zone_vessel_{vid}': name for vid, name in zones.items()})
        if self._last_rejection:
            values['last_plan_rejection'] = self._last_rejection
        if enc.collisions or enc.groundings:
            level, message = DiagnosticLevel.ERROR, (f'{enc.collisions} collision(s), '
                                                     f'{enc.groundings} grounding(s)')
        elif 'red' in zones.values():
            level, message = DiagnosticLevel.WARN, 'USV inside a vessel\'s red zone'
        elif self._plans_rejected and not self._have_plan:
            level, message = DiagnosticLevel.WARN, 'every plan so far was refused'
        else:
            level, message = DiagnosticLevel.OK, f'{goal_d:.0f} m to the goal'
        self._publish(DIAGNOSTICS, cv.make_diagnostic_array(
            name=f'{NODE_NAME}: simulation', level=level, message=message, values=values,
            stamp=cv.ns_to_stamp(self._sim_ns), hardware_id=sim.scenario.name))

    def achieved_real_time_factor(self) -> float:
        """Sim seconds per wall second since the loop started (0 before)."""
        if self._wall_start is None:
            return 0.0
        end = self._wall_end if self._wall_end is not None else time.monotonic()
        wall = end - self._wall_start
        return self.sim.time / wall if wall > 0 else 0.0

    # -- the simulation loop -------------------------------------------------------------
    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _run_guarded(self) -> None:
        try:
            self._run()
        except BaseException as exc:  # reported by main, exit code 1
            if not self.context.ok() or self._stop.is_set():
                return  # a signal shut the context down mid-publish: a normal stop
            self.error = exc
            self.get_logger().error(f'simulation stopped: {type(exc).__name__}: {exc}')
            self.done.set()

    def _run(self) -> None:
        cfg, sim = self.config, self.sim
        rtf = cfg.real_time_factor
        self._sim_ns = cv.sec_to_ns(sim.time)
        self._publish_clock()
        self._publish_static()
        waiting = cfg.wait_for_plan > 0
        self._publish_state(holding=waiting)
        self._publish_diagnostics(holding=waiting)
        if waiting:
            self._hold_for_first_plan()
        last_pub = math.floor(sim.time * cfg.publish_rate + 1e-9)
        last_diag = math.floor(sim.time * DIAGNOSTIC_RATE + 1e-9)
        self._wall_start = wall0 = time.monotonic()
        sim0 = sim.time
        ok = self.context.ok
        paced = 0 < rtf < math.inf
        while not self._stop.is_set() and ok():
            # the steps up to the next publish (or diagnostics, or time-limit) time run in one
            # Simulation.advance call; /clock and the state go out at its end
            n = self._steps_to_next_publish(last_pub, last_diag)
            if paced:
                now = time.monotonic()
                ahead = (sim.time + n * cfg.dt - sim0) / rtf - (now - wall0)
                if ahead > 0:
                    time.sleep(min(ahead, _MAX_SLEEP_S))
                    continue
                if ahead < -_MAX_LAG_S:  # fell behind (a stall): resume the pace from here
                    wall0, sim0 = now, sim.time
            self._take_plan()
            # until the first plan the USV stays frozen at its start (the planner reported
            # but had nothing to fly yet, e.g. no goal): the clock and the traffic run
            holding = cfg.wait_for_plan > 0 and not self._have_plan
            sim.advance(n, hold=holding, stop_at_goal=self.finish_reason is None)
            t = sim.time
            self._sim_ns = cv.sec_to_ns(t)
            self._publish_clock()
            k = math.floor(t * cfg.publish_rate + 1e-9)
            if k > last_pub:
                last_pub = k
                self._publish_state(holding)
                if cfg.lockstep_period > 0 and self._have_plan and self.finish_reason is None:
                    self._lockstep(t)
            k = math.floor(t * DIAGNOSTIC_RATE + 1e-9)
            if k > last_diag:
                last_diag = k
                self._publish_diagnostics(holding)
            if self.finish_reason is None:
                if sim.encounters.reached_goal:
                    self._finish('goal')
                elif t >= cfg.time_limit - 1e-9:
                    self._finish('time_limit')
                if self.finish_reason is not None and cfg.exit_on_finish:
                    break
        self._wall_end = time.monotonic()

    def _steps_to_next_publish(self, last_pub: int, last_diag: int) -> int:
        """Steps until the first one after which the state (``publish_rate``) or the
        diagnostics (1 Hz) are due, or the time limit is reached: the sim time is summed
        here as the dynamics sum it (``t += dt``), so the batch ends on the step that
        publishing each step found."""
        cfg = self.config
        t, dt, rate, limit = self.sim.time, cfg.dt, cfg.publish_rate, cfg.time_limit - 1e-9
        n = 0
        while True:
            t += dt
            n += 1
            if (math.floor(t * rate + 1e-9) > last_pub
                    or math.floor(t * DIAGNOSTIC_RATE + 1e-9) > last_diag or t >= limit):
                return n

    def _consumer_matched(self, topic: str) -> bool:
        """Whether a subscriber of ``topic`` other than the live bridge (which subscribes
        first when ``usv_demo --foxglove`` starts it before the nodes) is matched: the graph
        shows one and the publisher has more matches than the bridge's."""
        infos = self.get_subscriptions_info_by_topic(topic)
        bridges = sum(i.node_name == tp.LIVE_BRIDGE_NODE for i in infos)
        return (len(infos) > bridges
                and self._pubs[topic].get_subscription_count() > bridges)

    def _live_matched(self) -> bool:
        """Whether the live bridge (``wait_for_live``) is matched on every topic of ours it
        serves: it shows in the graph on each, and each publisher counts every subscriber the
        graph shows."""
        for topic in (t for t in tp.LIVE_TOPICS if t in self._pubs):
            infos = self.get_subscriptions_info_by_topic(topic)
            if not any(i.node_name == tp.LIVE_BRIDGE_NODE for i in infos) \
                    or self._pubs[topic].get_subscription_count() < len(infos):
                return False
        return True

    def _hold_for_first_plan(self) -> None:
        """Readiness (SPEC §7): hold the clock, the traffic and the USV until the first plan
        arrives or the planner reports on /diagnostics (at most ``wait_for_plan`` wall
        seconds), so a cold JIT compile in the planner changes no outcome; a planner that
        reports without a plan (no goal yet) gets its clock, the USV staying frozen at the
        start until the first plan. The start state (t = 0) is re-published every 0.25 s wall
        until /usv/odom and /obstacles/tracks have subscribers (the live bridge's not counted:
        :meth:`_consumer_matched`) and, with ``wait_for_live``, the live bridge is matched on
        every topic it serves (:meth:`_live_matched`: at 100x real time a bridge matched
        0.3-0.8 s wall late lost the run's first 30-80 s of sim time), and once more a second
        later (DDS may drop what is published before a subscriber is matched), so that the
        planner holds the inputs of its replan 0 (for t = 0); then the clock moves one
        publish period on, the USV frozen, and stands still there: inputs stamped after t = 0
        are what lets the planner's stamp-driven schedule run replan 0. A valid plan that
        arrives ends the waiting for subscribers at once (a planner without a tracks
        subscription does not hold the clock for ``wait_for_plan``)."""
        cfg, sim = self.config, self.sim
        deadline = time.monotonic() + cfg.wait_for_plan
        matched_at = None
        while not self._stop.is_set() and self.context.ok() and time.monotonic() < deadline:
            now = time.monotonic()
            with self._lock:
                arrived = self._pending_plan is not None
            if arrived:  # a valid plan is in: no more waiting on subscribers
                break
            if matched_at is None and self._consumer_matched(ODOM) \
                    and self._consumer_matched(TRACKS) \
                    and (not cfg.wait_for_live or self._live_matched()):
                matched_at = now
            if matched_at is not None and now - matched_at >= 1.0:
                break
            self._publish_clock()
            self._publish_state(holding=True)
            time.sleep(0.25)
        self._publish_state(holding=True)
        for _ in range(max(1, round(1.0 / (cfg.publish_rate * cfg.dt)))):
            sim.hold()
        self._sim_ns = cv.sec_to_ns(sim.time)
        last = -math.inf
        while not self._stop.is_set() and self.context.ok():
            with self._lock:
                arrived = self._pending_plan is not None
            if arrived or self._planner_reported.is_set():
                return
            now = time.monotonic()
            if now >= deadline:
                self.get_logger().warning(
                    f'no plan within wait_for_plan = {cfg.wait_for_plan:g} s (wall): starting '
                    'without one (the USV brakes and holds)')
                return
            if now - last >= 0.5:
                last = now
                self._publish_clock()
                self._publish_state(holding=True)
                self._publish_diagnostics(holding=True)
            time.sleep(0.01)

    def _lockstep(self, t: float) -> None:
        """Lockstep with the planner (``lockstep_period``): once the inputs of replan k (the
        first state stamped after ``t_k = k * lockstep_period``) are out, hold the clock until
        the planner reports replan k (or a later one) on /diagnostics and the plan it says it
        published has arrived, for at most ``lockstep_timeout`` wall seconds."""
        cfg = self.config
        period = cfg.lockstep_period
        next_k = first_replan_after(t, period)
        if self._lock_k is None:  # the first replan after the first plan
            self._lock_k = next_k
        if not is_after(t, self._lock_k * period):  # not yet replan k's inputs
            return
        k, self._lock_k = self._lock_k, next_k
        wall0 = time.monotonic()
        deadline = wall0 + cfg.lockstep_timeout
        while not self._stop.is_set() and self.context.ok():
            with self._lock:
                index, published, start = self._report
                arrived = (not is_after(start, self._last_plan_stamp)
                           or abs(self._refused_plan_stamp - start) <= AFTER_EPS_S)
            if index >= k and (not published or arrived):
                break
            now = time.monotonic()
            if now >= deadline:
                self.lockstep_timeouts += 1
                self.get_logger().warning(
                    f'lockstep: no report of replan {k} (t = {k * period:g} s) within '
                    f'lockstep_timeout = {cfg.lockstep_timeout:g} s wall '
                    f'(latest: replan {index}); the clock goes on',
                    throttle_duration_sec=WARN_THROTTLE_S)
                break
            self._replan_event.wait(min(0.05, deadline - now))
            self._replan_event.clear()
        self.lockstep_holds += 1
        self.lockstep_hold_wall_s += time.monotonic() - wall0

    def _finish(self, reason: str) -> None:
        self._scene_tick(force=True)  # the scene as the run ends
        self.finish_reason = reason
        self._wall_end = time.monotonic()
        sim = self.sim
        self.get_logger().info(
            f'finished ({reason}) at t = {sim.time:.2f} s sim, '
            f'{self.achieved_real_time_factor():.1f}x real time: '
            + json.dumps(sim.summary()))
        if self.config.exit_on_finish:
            self.done.set()  # ends spin_until_shutdown() in main
        else:
            self.write_summary()
            self._wall_end = None

    def write_summary(self, reason: str | None = None) -> Path | None:
        """Write the summary JSON (if configured); returns its path."""
        path = self.config.summary_file
        if path is None:
            return None
        data = dict(self.sim.summary())
        data['end_reason'] = reason or self.finish_reason or 'interrupted'
        data['sim_time_s'] = float(self.sim.time)
        data['first_plan_s'] = self.first_plan_s
        if self.config.lockstep_period > 0:
            data['lockstep'] = {'period_s': self.config.lockstep_period,
                                'holds': self.lockstep_holds,
                                'hold_wall_s': self.lockstep_hold_wall_s,
                                'timeouts': self.lockstep_timeouts}
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + '.tmp')
        tmp.write_text(json.dumps(data, indent=2) + '\n')
        tmp.replace(path)
        self.summary_written = True
        return path


def _status_value(status, key: str) -> str | None:
    for kv in status.values:
        if kv.key == key:
            return kv.value
    return None


def _replan_report(status) -> tuple[int, bool, float] | None:
    """:func:`usv_interfaces_py.lockstep.replan_report` of a planner ``DiagnosticStatus``."""
    return replan_report({kv.key: kv.value for kv in status.values})


# --- startup -----------------------------------------------------------------------------
def declare_config(node) -> SimulatorConfig:
    """Declare :data:`PARAMETERS` on ``node`` (read only, with ranges) and validate them.

    Raises:
        ConfigError: a parameter override has the wrong type or value.
    """
    values = declare_parameters(node, PARAMETERS)
    if node.get_parameter('use_sim_time').value:
        raise ConfigError('use_sim_time', True, 'the simulator is the /clock source and runs '
                          'on its own time: leave use_sim_time false')
    return SimulatorConfig.from_values(values)


def build_simulation(config: SimulatorConfig) -> Simulation:
    """Load the scenario and vessel parameters and build the :class:`Simulation`.

    Raises:
        StartupError: a one-line reason (the file and the field).
    """
    try:
        scenario = with_traffic(load_scenario(resolve_config_file(config.scenario)),
                                config.traffic)
        vp = (resolve_config_file(config.vessel_params) if config.vessel_params
              else vessel_params_path(scenario))
        params = load_vessel_params(vp)
    except FileNotFoundError as exc:
        raise StartupError(f'scenario {config.scenario!r}: {exc}') from None
    except ScenarioError as exc:
        raise StartupError(str(exc)) from None
    except ValueError as exc:  # vessel parameters
        raise StartupError(str(exc)) from None
    why = check_grid_suits_vessel(scenario.grid_resolution, params)
    if why:
        raise StartupError(f'scenario {config.scenario!r}: {why}')
    rng = np.random.default_rng(config.seed)
    try:
        return Simulation(scenario, params, dt=config.dt, rng=rng,
                          sigma_pos=config.tracker_sigma_pos,
                          sigma_vel=config.tracker_sigma_vel,
                          goal_tolerance_m=config.goal_tolerance_m)
    except ValueError as exc:
        raise StartupError(str(exc)) from None


def _error(message: str) -> int:
    print(f'{NODE_NAME}: error: {message}'.replace('\n', ' '), file=sys.stderr, flush=True)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Run the simulator node; ``argv`` as for ``rclpy.init(args=...)`` (ROS args)."""
    try:
        init_rclpy(sys.argv if argv is None else argv)
    except ConfigError as exc:
        return _error(str(exc))
    node = recorder = None
    try:
        node_executor()  # now, while the context is valid (spin.py)
        node = SimulatorNode()
        config = node.config
        sim = build_simulation(config)
        if config.record:
            recorder = BagRecorder(config.record, custom_data={
                'scenario': str(config.scenario), 'node': NODE_NAME,
                'config': json.dumps(config.to_values())})
        node.setup(sim, recorder)
    except (ConfigError, StartupError, RecorderError, KeyboardInterrupt,
            ExternalShutdownException, RCLError) as exc:
        if recorder is not None:
            recorder.close()
        if node is not None:
            node.destroy_node()
        stopped = not isinstance(exc, (ConfigError, StartupError, RecorderError))
        if stopped and rclpy.ok():
            raise
        rclpy.try_shutdown()
        if stopped:  # SIGINT/SIGTERM during start-up: a clean stop, the bag closed whole
            print(f'{NODE_NAME}: stopped during start-up', file=sys.stderr, flush=True)
            return 0
        return _error(str(exc))
    code = 0
    try:
        node.get_logger().info(
            f'scenario {sim.scenario.name} ({config.scenario}), traffic {config.traffic}, '
            f'dt {config.dt} s, '
            + (f'{config.real_time_factor:g}x real time'
               if 0 < config.real_time_factor < math.inf else 'as fast as possible')
            + (f', recording to {config.record}' if config.record else ''))
        node.start()
        spin_until_shutdown(node, done=node.done)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # a signal between start-up and the first spin: the summary and bag below
    finally:
        node.stop()
        if recorder is not None:
            recorder.close()
        if node.error is not None:
            code = 1
        elif not node.summary_written:  # (exit_on_finish false wrote it at the finish)
            path = node.write_summary(node.finish_reason or 'interrupted')
            if path is not None:
                print(f'{NODE_NAME}: {node.finish_reason or "interrupted"}: summary in {path}',
                      file=sys.stderr, flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
