"""Topic names, frames, message types and QoS profiles of the usv_planner graph (SPEC §4).

Frames follow REP 103/105: ``map`` is a local ENU frame in metres, yaw [rad]
counter-clockwise from +x; ``base_link`` is the USV's body frame (x forward, y port).

QoS choices
-----------
* ``/obstacles/static`` and ``/plan``: reliable, transient-local, keep-last 1
  (:data:`LATCHED_QOS`). The static map changes rarely and a plan is only
  meaningful as "the latest one": a node that starts late (the simulator, a
  recorder, RViz) receives the last value immediately. A *subscriber* must
  also ask for transient-local to get the stored sample; a volatile subscriber
  still matches, it just gets no history.
* ``/clock``: best-effort, keep-last 1 (:data:`CLOCK_QOS`), what rclcpp's
  ``ClockQoS`` gives and what ``ros2 bag play --clock`` and the Gazebo bridge
  publish; rclpy's ``TimeSource`` subscribes best-effort, depth 1. A reliable
  ``/clock`` publisher would match it too, but a best-effort one would not match
  a reliable subscriber, so subscribers here use best-effort.
* everything else: reliable, volatile, keep-last 10 (:data:`DEFAULT_QOS`), what
  subscriptions ask for (:func:`qos_for`).
* the publishers of the topics the live view serves and that are not latched
  (:data:`HISTORY_TOPICS`: ``/usv/odom``, ``/obstacles/tracks``, ``/plan/markers``,
  ``/scene/markers``, ``/diagnostics``, ``/usv/power``) *offer* reliable, transient-local,
  keep-last 10 (:data:`HISTORY_QOS`, :func:`publisher_qos`): a transient-local subscriber
  (the live bridge, ``usv_tools.live``) is sent the writer's last 10 samples when DDS
  discovery matches it, so the messages a node sends before discovery has matched the two
  (its first ~0.1 s) are not lost to it (issue #21: 11-20 of ~61,700 per run were, with
  volatile writers). A volatile subscriber (the nodes' own, through :func:`qos_for`)
  matches a transient-local writer and gets no history: the closed loop sees what it saw
  with volatile writers. A transient-local *subscriber* does not match a volatile writer
  (DDS's request-vs-offer rule: no message, an incompatible-QoS event on DURABILITY), so
  whoever subscribes transient-local must know the writers offer it (:func:`offers_history`).

Power topic
-----------
``/usv/power`` is ``std_msgs/msg/Float64MultiArray`` with ``data = [power, energy]``:
electrical power drawn by the propulsion motors [W] and energy used since the
start of the run [J]. The layout carries one dimension labelled
:data:`POWER_LAYOUT_LABEL`. Use :func:`usv_interfaces_py.convert.power_to_msg` /
:func:`~usv_interfaces_py.convert.msg_to_power`. The message has no header: the
time is the publisher's clock at publication (and the bag's receive time).

This module imports rclpy lazily: the names, frames and types are plain strings;
only :func:`qos_for`, :func:`publisher_qos` (and the ``*_QOS`` attributes, built on first
access) need rclpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

__all__ = [
    'BASE_FRAME',
    'CLOCK',
    'DIAGNOSTICS',
    'GOAL',
    'LATCHED_TOPICS',
    'LIVE_BRIDGE_NODE',
    'LIVE_TOPICS',
    'MAP_FRAME',
    'HISTORY_TOPICS',
    'MARKERS',
    'ODOM',
    'PLAN',
    'POWER',
    'POWER_LAYOUT_LABEL',
    'SCENE',
    'RUN_ID_KEY',
    'STATIC',
    'TOPIC_TYPES',
    'TRACKS',
    'offers_history',
    'publisher_qos',
    'qos_for',
]

# --- topics ---------------------------------------------------------------------------
CLOCK = '/clock'
ODOM = '/usv/odom'
TRACKS = '/obstacles/tracks'
STATIC = '/obstacles/static'
GOAL = '/goal_pose'
PLAN = '/plan'
MARKERS = '/plan/markers'
#: the simulator's scene of the run (islands and margins, hulls, domains, plan, flown track)
SCENE = '/scene/markers'
DIAGNOSTICS = '/diagnostics'
#: ``DiagnosticStatus.name`` of the planner's reports on :data:`DIAGNOSTICS` (the simulator
#: holds its clock until the planner has reported once, SPEC §7 "Readiness")
PLANNER_STATUS = 'usv_planner: planner'
#: key of the run's identity in the planner's reports (``<scenario>:<start time>:<pid>``):
#: a simulator given a ``run_id`` counts only the reports of that run (lockstep, readiness)
RUN_ID_KEY = 'run_id'
POWER = '/usv/power'
#: node name of the live bridge (``usv_tools.live``): a subscriber that is not a consumer of
#: the closed loop (the simulator's readiness does not count it as the planner)
LIVE_BRIDGE_NODE = 'usv_live_bridge'

# --- frames ---------------------------------------------------------------------------
MAP_FRAME = 'map'
BASE_FRAME = 'base_link'

POWER_LAYOUT_LABEL = 'power_W,energy_J'

#: Topic -> ROS 2 interface type string (``package/msg/Name``).
TOPIC_TYPES: dict[str, str] = {
    CLOCK: 'rosgraph_msgs/msg/Clock',
    ODOM: 'nav_msgs/msg/Odometry',
    TRACKS: 'sensor_msgs/msg/PointCloud2',
    STATIC: 'sensor_msgs/msg/PointCloud2',
    GOAL: 'geometry_msgs/msg/PoseStamped',
    PLAN: 'nav_msgs/msg/Path',
    MARKERS: 'visualization_msgs/msg/MarkerArray',
    SCENE: 'visualization_msgs/msg/MarkerArray',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
    POWER: 'std_msgs/msg/Float64MultiArray',
}

#: Topics published reliable + transient-local, depth 1 (late joiners get the last one).
LATCHED_TOPICS: frozenset[str] = frozenset({STATIC, PLAN})

#: Topics whose publishers offer reliable + transient-local, keep-last :data:`DEFAULT_DEPTH`
#: (:data:`HISTORY_QOS`) while their subscriptions stay volatile (:data:`DEFAULT_QOS`): the
#: live view's topics that are not latched (see the module docstring).
HISTORY_TOPICS: frozenset[str] = frozenset({ODOM, TRACKS, MARKERS, SCENE, DIAGNOSTICS, POWER})

#: What the live bridge (``usv_tools.live``, node :data:`LIVE_BRIDGE_NODE`) serves: SPEC §4's
#: topics and the simulator's scene (a simulator given ``wait_for_live`` holds its clock
#: until the bridge has matched its share of them)
LIVE_TOPICS: tuple[str, ...] = (ODOM, TRACKS, STATIC, PLAN, MARKERS, SCENE, DIAGNOSTICS, POWER)

DEFAULT_DEPTH = 10


def _profile(depth: int, *, reliable: bool = True, transient: bool = False) -> QoSProfile:
    """A keep-last ``depth`` profile: reliable or best effort, transient-local or volatile."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE),
    )


def _latched_qos() -> QoSProfile:
    return _profile(1, transient=True)


def _default_qos() -> QoSProfile:
    return _profile(DEFAULT_DEPTH)


def _history_qos() -> QoSProfile:
    return _profile(DEFAULT_DEPTH, transient=True)


def _clock_qos() -> QoSProfile:
    return _profile(1, reliable=False)


_QOS_FACTORIES = {
    'LATCHED_QOS': _latched_qos,
    'DEFAULT_QOS': _default_qos,
    'HISTORY_QOS': _history_qos,
    'CLOCK_QOS': _clock_qos,
}


def qos_for(topic: str) -> QoSProfile:
    """Return a fresh QoS profile for a subscription to ``topic`` (one of the constants
    above), and for its publishers unless ``topic`` is one of :data:`HISTORY_TOPICS`
    (:func:`publisher_qos`).

    Unknown topics get the default (reliable, volatile, depth 10).
    """
    if topic in LATCHED_TOPICS:
        return _latched_qos()
    if topic == CLOCK:
        return _clock_qos()
    return _default_qos()


def publisher_qos(topic: str) -> QoSProfile:
    """Return a fresh QoS profile for a publisher of ``topic``: :data:`HISTORY_QOS`
    (transient-local, keep-last 10) for :data:`HISTORY_TOPICS`, else :func:`qos_for`."""
    if topic in HISTORY_TOPICS:
        return _history_qos()
    return qos_for(topic)


def offers_history(topic: str) -> bool:
    """Whether the publishers of ``topic`` offer transient-local durability by this contract
    (:data:`LATCHED_TOPICS` and :data:`HISTORY_TOPICS`): a transient-local subscription
    matches them (and only them)."""
    return topic in LATCHED_TOPICS or topic in HISTORY_TOPICS


def __getattr__(name: str) -> Any:
    """Build ``LATCHED_QOS``, ``DEFAULT_QOS``, ``HISTORY_QOS`` and ``CLOCK_QOS`` on first
    access (PEP 562)."""
    factory = _QOS_FACTORIES.get(name)
    if factory is None:
        msg = f'module {__name__!r} has no attribute {name!r}'
        raise AttributeError(msg)
    value = factory()
    globals()[name] = value
    return value
