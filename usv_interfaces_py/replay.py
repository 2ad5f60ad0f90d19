"""Play a recorded bag's messages back into a live ROS 2 graph and collect the answers.

:func:`play_bag` publishes the raw CDR bytes of the chosen topics exactly as recorded, at
the recorded timing (bag timestamps, the recorder's receive times) divided by ``rate``,
and records what arrives on the ``collect`` topics meanwhile. It knows nothing of the
planner: :mod:`usv_tools.replay` builds the planner-specific comparison on top.

Before the first message it waits until every topic in ``require_subscribers`` has a
matched subscriber, so that a node that just started does not miss the beginning (DDS
discovery takes a moment; reliable volatile topics only deliver to matched readers).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .bag import message_class, read_raw
from .errors import BagError
from .topics import CLOCK, GOAL, ODOM, PLAN, STATIC, TRACKS, TOPIC_TYPES, qos_for

__all__ = ['INPUT_TOPICS', 'PlaybackResult', 'bag_custom_data', 'play_bag']

#: What a planner subscribes to (and what the replay publishes by default).
INPUT_TOPICS: tuple[str, ...] = (CLOCK, ODOM, TRACKS, STATIC, GOAL)


@dataclass
class PlaybackResult:
    """What :func:`play_bag` published and collected.

    ``collected[topic]`` is a list of ``(wall_time_s, rclpy message)`` in arrival order.
    """

    published: dict[str, int]
    collected: dict[str, list[tuple[float, Any]]] = field(default_factory=dict)
    duration_s: float = 0.0


def bag_custom_data(bag_dir: str | Path) -> dict[str, str]:
    """The ``custom_data`` strings of a rosbag2 bag's ``metadata.yaml`` ({} if none)."""
    meta = Path(bag_dir) / 'metadata.yaml'
    if not meta.exists():
        msg = f'bag {bag_dir} has no metadata.yaml (not a complete rosbag2 bag)'
        raise BagError(msg)
    data = yaml.safe_load(meta.read_text()) or {}
    info = data.get('rosbag2_bagfile_information', {})
    return dict(info.get('custom_data') or {})


def play_bag(
    bag_dir: str | Path,
    *,
    context: Any,
    rate: float = 1.0,
    topics: Collection[str] = INPUT_TOPICS,
    collect: Collection[str] = (PLAN,),
    collect_qos: Mapping[str, Any] | None = None,
    require_subscribers: Collection[str] = (ODOM,),
    discovery_timeout_s: float = 20.0,
    settle: Any = None,
    settle_timeout_s: float = 30.0,
    node_name: str = 'bag_replay',
) -> PlaybackResult:
    """Publish ``topics`` of the bag into the graph of ``context``; collect ``collect``.

    Args:
        bag_dir: rosbag2 directory (MCAP or SQLite3).
        context: an initialised ``rclpy.context.Context``.
        rate: playback speed; 2.0 plays twice as fast as recorded. ``<= 0``: no pacing.
        topics: topics to publish (those missing from the bag are skipped).
        collect: topics to subscribe to while playing. ``/plan`` is collected with a
            reliable, transient-local, depth-1000 reader so that no plan is lost.
        collect_qos: QoS per collected topic, overriding the defaults.
        require_subscribers: wait until each of these has a matched subscriber first.
        settle: after the last message, a callable ``settle(collected) -> bool`` polled
            until it returns True (or ``settle_timeout_s``); None = return at once.
    Raises:
        BagError: the bag cannot be read, or a required subscriber never appeared.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    messages = list(read_raw(bag_dir, topics))
    if not messages:
        msg = f'bag {bag_dir} has none of the topics {sorted(topics)}'
        raise BagError(msg)
    node = rclpy.create_node(node_name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    lock = threading.Lock()
    result = PlaybackResult(published={}, collected={t: [] for t in collect})
    stop = threading.Event()

    def make_cb(topic: str) -> Callable[[Any], None]:
        def cb(msg: Any) -> None:
            with lock:
                result.collected[topic].append((time.monotonic(), msg))
        return cb

    for topic in collect:
        qos = (collect_qos or {}).get(topic)
        if qos is None:
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if topic == PLAN
                             else DurabilityPolicy.VOLATILE)
        node.create_subscription(message_class(TOPIC_TYPES[topic]), topic, make_cb(topic), qos)

    types = {t: mt for t, mt, _, _ in messages}
    pubs = {t: node.create_publisher(message_class(mt), t, qos_for(t)) for t, mt in types.items()}

    def spin() -> None:
        while not stop.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, name='replay-spin', daemon=True)
    spinner.start()
    try:
        deadline = time.monotonic() + discovery_timeout_s
        for topic in require_subscribers:
            if topic not in pubs:
                continue
            while pubs[topic].get_subscription_count() == 0:
                if time.monotonic() > deadline:
                    msg = (f'no subscriber on {topic} within {discovery_timeout_s} s: is the '
                           'node running on this ROS_DOMAIN_ID?')
                    raise BagError(msg)
                time.sleep(0.05)
        time.sleep(0.3)  # let the reader side of the match settle too
        t_start = time.monotonic()
        t0_ns = messages[0][2]
        for topic, _, t_ns, data in messages:
            if rate > 0:
                wait = t_start + (t_ns - t0_ns) * 1e-9 / rate - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
            pubs[topic].publish(bytes(data))
            result.published[topic] = result.published.get(topic, 0) + 1
        result.duration_s = time.monotonic() - t_start
        if settle is not None:
            deadline = time.monotonic() + settle_timeout_s
            while time.monotonic() < deadline:
                with lock:
                    done = settle(result.collected)
                if done:
                    break
                time.sleep(0.05)
    finally:
        stop.set()
        spinner.join(timeout=2.0)
        executor.remove_node(node)
        node.destroy_node()
    return result
