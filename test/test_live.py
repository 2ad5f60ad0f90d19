"""The live bridge (usv_tools.live, issue #21 items 1 and 3) with a real WebSocket client over a
real socket, fed by a real rclpy publisher over DDS: the client speaks the Foxglove WebSocket
protocol (server info, advertised channels, subscribe, binary message frames) and decodes
``/plan`` and ``/plan/markers`` from the frames with mcap-ros2-support's deserializer and the
advertised schemas, which are compared with what was published."""

from __future__ import annotations

import asyncio
import json
import math
import struct

import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from usv_interfaces_py import topics as tp
from usv_interfaces_py.convert import array_to_path
from usv_interfaces_py.markers import scene_markers, track_markers
from usv_interfaces_py.recording import message_definition
from usv_interfaces_py.scenario import load_scenario
from usv_tools.live import BRIDGED_TOPICS, LiveBridge

websockets = pytest.importorskip('websockets')

#: the Foxglove WebSocket protocol's subprotocols: the classic name and foxglove-sdk's
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
N = 6  # messages of each topic the client must receive


def plan_rows(i: int) -> np.ndarray:
    n = 5 + i
    t = 10.0 * i + np.arange(n) * 20.0
    return np.column_stack([t, 500.0 + 100.0 * np.arange(n), np.full(n, 5000.0 + i),
                            np.zeros(n), np.full(n, 5.0)])


def markers(i: int):
    from builtin_interfaces.msg import Time
    return track_markers([np.array([[0.0, i], [100.0, 2.0 * i], [300.0, 3.0 * i]])],
                         stamp=Time(sec=i, nanosec=0))


async def _recv_json(ws, op: str, timeout: float = 20.0) -> dict:
    while True:
        frame = await asyncio.wait_for(ws.recv(), timeout)
        if isinstance(frame, str):
            data = json.loads(frame)
            if data.get('op') == op:
                return data


def test_bridge_serves_plan_and_markers_to_a_websocket_client(rclpy_context):
    from visualization_msgs.msg import MarkerArray
    from nav_msgs.msg import Path as PathMsg
    import rclpy

    node = rclpy.create_node('live_test_publisher', context=rclpy_context)
    pub_plan = node.create_publisher(PathMsg, tp.PLAN, tp.qos_for(tp.PLAN))
    pub_markers = node.create_publisher(MarkerArray, tp.MARKERS, tp.qos_for(tp.MARKERS))
    published = {tp.PLAN: [], tp.MARKERS: []}
    received = {tp.PLAN: [], tp.MARKERS: []}
    wire = {tp.PLAN: set(), tp.MARKERS: set()}
    for topic, cls in ((tp.PLAN, PathMsg), (tp.MARKERS, MarkerArray)):
        node.create_subscription(cls, topic, lambda data, t=topic: wire[t].add(bytes(data)),
                                 tp.qos_for(topic), raw=True)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)

    def index_of(topic, msg):
        """Which of our messages ``msg`` (decoded from a frame) is, by its content."""
        if topic == tp.PLAN:
            i = msg.header.stamp.sec // 10
            ok = i < len(published[topic]) and len(msg.poses) == len(plan_rows(i))
        else:
            i = msg.markers[0].header.stamp.sec if msg.markers else -1
            ok = 0 <= i < len(published[topic]) and msg.markers[0].ns == 'predicted_tracks'
        return i if ok else None

    async def client(url: str) -> dict:
        async with websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None) as ws:
            assert ws.subprotocol in SUBPROTOCOLS
            info = await _recv_json(ws, 'serverInfo')
            assert 'time' in info['capabilities'] and 'cdr' in info['supportedEncodings']
            channels = {}
            while set(channels) != set(BRIDGED_TOPICS):
                for ch in (await _recv_json(ws, 'advertise'))['channels']:
                    channels[ch['topic']] = ch
            for topic, ch in channels.items():
                assert ch['encoding'] == 'cdr' and ch['schemaEncoding'] == 'ros2msg'
                assert ch['schemaName'] == tp.TOPIC_TYPES[topic]
                assert ch['schema'] == message_definition(tp.TOPIC_TYPES[topic])
            subs = {1: channels[tp.PLAN], 2: channels[tp.MARKERS]}
            await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                {'id': sid, 'channelId': ch['id']} for sid, ch in subs.items()]}))
            decoders = {sid: DecoderFactory().decoder_for('cdr', Schema(
                id=sid, name=ch['schemaName'], encoding='ros2msg', data=ch['schema'].encode()))
                for sid, ch in subs.items()}
            i = 0
            while min(len(v) for v in received.values()) < N:
                assert i < 400, f'the client received {received!r} of {i} published each'
                plan, arr = array_to_path(plan_rows(i)), markers(i)
                pub_plan.publish(plan)
                pub_markers.publish(arr)
                published[tp.PLAN].append(plan)
                published[tp.MARKERS].append(arr)
                i += 1
                for _ in range(4):
                    executor.spin_once(timeout_sec=0.0)
                try:
                    while True:
                        frame = await asyncio.wait_for(ws.recv(), 0.05)
                        if isinstance(frame, bytes) and frame[0] == 0x01:  # message data
                            sid, log_time = struct.unpack_from('<IQ', frame, 1)
                            payload = frame[13:]
                            topic = subs[sid]['topic']
                            received[topic].append((payload, decoders[sid](payload)))
                except TimeoutError:
                    pass
            return channels

    bridge = LiveBridge(port=0)
    try:
        bridge.start()
        assert bridge.host == '127.0.0.1' and bridge.port > 0
        asyncio.run(client(bridge.url))
    finally:
        bridge.close()
        idle = 0
        while idle < 10:  # every raw sample our own subscriber was sent
            before = sum(len(w) for w in wire.values())
            executor.spin_once(timeout_sec=0.05)
            idle = idle + 1 if sum(len(w) for w in wire.values()) == before else 0
        executor.shutdown()
        node.destroy_node()

    for topic in (tp.PLAN, tp.MARKERS):
        # ours by content (a frame from another process sharing the domain on this machine
        # is left out); each exactly the bytes DDS delivered to a raw subscriber of our own
        ours = [(p, m) for p, m in received[topic] if index_of(topic, m) is not None]
        assert len(ours) >= N - 1, (topic, len(received[topic]))
        for p, _ in ours:
            assert p in wire[topic], f'{topic}: a frame that is not the bytes published'
        received[topic] = ours
        idx = [index_of(topic, m) for _, m in ours]
        # in order, none lost after the first (which may have come before the subscription)
        assert idx == sorted(idx)
        assert idx[-1] - idx[1] == len(idx) - 2, idx
    for payload, msg in received[tp.PLAN]:
        i = index_of(tp.PLAN, msg)
        rows = plan_rows(i)
        assert msg.header.frame_id == 'map' and len(msg.poses) == len(rows)
        for pose, row in zip(msg.poses, rows):
            assert pose.pose.position.x == pytest.approx(row[1])
            assert pose.pose.position.y == pytest.approx(row[2])
            assert pose.header.stamp.sec + pose.header.stamp.nanosec * 1e-9 == \
                pytest.approx(row[0])
    for payload, msg in received[tp.MARKERS]:
        i = index_of(tp.MARKERS, msg)
        (m,) = msg.markers
        assert m.ns == 'predicted_tracks' and m.header.stamp.sec == i
        assert [(p.x, p.y) for p in m.points] == [(0.0, i), (100.0, 2.0 * i), (300.0, 3.0 * i)]


def test_scene_markers_round_trip_through_the_advertised_schema(tmp_path):
    """The scene (the biggest message) decodes with the schema the bridge advertises."""
    from builtin_interfaces.msg import Time
    from rclpy.serialization import serialize_message

    scenario = load_scenario('config/workspace1.yaml')
    vessels = np.array([[v.id, v.x, v.y, v.speed * math.cos(v.heading),
                         v.speed * math.sin(v.heading), v.heading, v.speed, v.length, v.beam]
                        for v in scenario.vessels])
    scene = scene_markers(stamp=Time(sec=3), islands=scenario.static_obstacles,
                          safety_distance=scenario.ship_domain.usv_safety_distance,
                          usv_pose=scenario.start[:3], usv_size=(88.0, 13.0), vessels=vessels,
                          domain=scenario.ship_domain, plan_xy=[(0, 0), (1, 1)],
                          track_xy=[(0, 0)])
    schema = Schema(id=1, name='visualization_msgs/msg/MarkerArray', encoding='ros2msg',
                    data=message_definition('visualization_msgs/msg/MarkerArray').encode())
    decoded = DecoderFactory().decoder_for('cdr', schema)(serialize_message(scene))
    assert [m.ns for m in decoded.markers] == [m.ns for m in scene.markers]
    track = [m for m in decoded.markers if m.ns == 'scene/track'][0]
    assert track.action == 2  # one point: nothing to draw, DELETE


def test_a_scene_kept_between_calls_draws_what_scene_markers_draws():
    """markers.Scene builds the islands once and re-stamps them: each call's array equals
    scene_markers' of the same arguments, stamps included, as the vessels move."""
    from builtin_interfaces.msg import Time

    from usv_interfaces_py.markers import Scene

    scenario = load_scenario('config/workspace1.yaml')
    common = dict(safety_distance=scenario.ship_domain.usv_safety_distance,
                  usv_size=(88.0, 13.0), domain=scenario.ship_domain)
    scene = Scene(islands=scenario.static_obstacles, **common)
    for k in range(3):
        vessels = np.array([[v.id, v.x + 50.0 * k, v.y, v.speed * math.cos(v.heading),
                             v.speed * math.sin(v.heading), v.heading, v.speed, v.length,
                             v.beam] for v in scenario.vessels])
        now = dict(stamp=Time(sec=5 * k), usv_pose=(100.0 * k, 0.0, 0.1 * k),
                   vessels=vessels, plan_xy=[(0, 0), (k + 1, 1)],
                   track_xy=[(0, 0), (k, 2)])
        got = scene.markers(**now)
        assert got == scene_markers(islands=scenario.static_obstacles, **common, **now)
        assert {m.header.stamp.sec for m in got.markers} == {5 * k}


def test_foxglove_layout_names_only_bridged_topics():
    """docs/foxglove_layout.json: a 3D scene, speed and energy plots and the diagnostics, on
    topics the bridge serves (and a layout tree that names only panels it configures)."""
    from pathlib import Path
    import re

    root = Path(__file__).resolve().parent.parent
    layout = json.loads((root / 'docs' / 'foxglove_layout.json').read_text())
    panels = layout['configById']
    kinds = {pid.split('!')[0] for pid in panels}
    assert {'3D', 'Plot', 'DiagnosticSummary'} <= kinds

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])

    assert sorted(leaves(layout['layout'])) == sorted(panels)
    text = json.dumps(panels)
    named = set(re.findall(r'"(/[a-z_/]+?)(?:[."\[])', text))
    assert named, text
    assert named <= set(BRIDGED_TOPICS), named - set(BRIDGED_TOPICS)
    assert {'/scene/markers', '/usv/odom', '/usv/power', '/diagnostics'} <= named


def _bridged_messages(k: int) -> dict:
    """``k`` distinct messages of each bridged topic (one of each latched one, which keeps
    only its last), by the stamp or the data."""
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import PointCloud2
    from std_msgs.msg import Float64MultiArray
    from visualization_msgs.msg import Marker, MarkerArray

    def stamped(cls, i):
        msg = cls()
        msg.header.stamp, msg.header.frame_id = Time(sec=100 + i), 'map'
        return msg

    def markers_of(ns, i):
        m = Marker(ns=ns, id=i)
        m.header.stamp = Time(sec=100 + i)
        return MarkerArray(markers=[m])

    make = {
        tp.ODOM: lambda i: stamped(Odometry, i),
        tp.TRACKS: lambda i: stamped(PointCloud2, i),
        tp.STATIC: lambda i: stamped(PointCloud2, i),
        tp.PLAN: lambda i: array_to_path(plan_rows(i)),
        tp.MARKERS: lambda i: markers_of('predicted_tracks', i),
        tp.SCENE: lambda i: markers_of('scene/track', i),
        tp.DIAGNOSTICS: lambda i: DiagnosticArray(
            header=stamped(Odometry, i).header, status=[DiagnosticStatus(name=f'n{i}')]),
        tp.POWER: lambda i: Float64MultiArray(data=[float(i), 10.0 * i]),
    }
    return {t: [make[t](i) for i in range(1 if t in tp.LATCHED_TOPICS else k)]
            for t in BRIDGED_TOPICS}


def test_a_client_subscribed_before_the_nodes_start_gets_every_message(rclpy_context):
    """Issue #21, "drops no message": the bridge and a subscribed client first, then a node
    (its own DDS participant) whose publishers offer the contract's QoS
    (:func:`usv_interfaces_py.topics.publisher_qos`) publishes at once, before discovery can
    have matched it to the bridge (what the simulator and the planner do at a run's start).
    The client receives every message, in order, byte for byte: the transient-local history
    (keep-last 10) carries what volatile writers lost to the discovery race. Deterministic:
    no more than the history depth is published per topic; the only wait is for the frames
    (a 60 s bound that only a failure reaches)."""
    import rclpy
    from rclpy.qos import DurabilityPolicy
    from rclpy.serialization import deserialize_message

    messages = _bridged_messages(tp.DEFAULT_DEPTH)
    received: dict[str, list[bytes]] = {t: [] for t in BRIDGED_TOPICS}
    node_ctx = rclpy.Context()

    async def client(bridge: LiveBridge) -> None:
        async with websockets.connect(bridge.url, subprotocols=SUBPROTOCOLS,
                                      max_size=None) as ws:
            await _recv_json(ws, 'serverInfo')
            channels = {}
            while set(channels) != set(BRIDGED_TOPICS):
                for ch in (await _recv_json(ws, 'advertise'))['channels']:
                    channels[ch['topic']] = ch
            subs = {sid: ch['topic'] for sid, ch in enumerate(channels.values(), start=1)}
            await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                {'id': sid, 'channelId': channels[t]['id']} for sid, t in subs.items()]}))
            loop = asyncio.get_running_loop()
            deadline = loop.time() + 60.0
            while not all(bridge.subscribed(t) for t in BRIDGED_TOPICS):
                assert loop.time() < deadline, 'the server never took the subscriptions'
                await asyncio.sleep(0.01)
            # the "nodes" start now: publishers and their first messages at once
            rclpy.init(context=node_ctx)
            node = rclpy.create_node('live_test_nodes', context=node_ctx)
            pubs = {t: node.create_publisher(type(messages[t][0]), t, tp.publisher_qos(t))
                    for t in BRIDGED_TOPICS}
            for t in BRIDGED_TOPICS:
                assert pubs[t].qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                for msg in messages[t]:
                    pubs[t].publish(msg)
            try:
                while any(len(received[t]) < len(messages[t]) for t in BRIDGED_TOPICS):
                    timeout = deadline - loop.time()
                    assert timeout > 0, {t: (len(received[t]), len(messages[t]))
                                         for t in BRIDGED_TOPICS}
                    try:
                        frame = await asyncio.wait_for(ws.recv(), timeout)
                    except TimeoutError:
                        continue
                    if isinstance(frame, bytes) and frame[0] == 0x01:  # message data
                        sid = struct.unpack_from('<I', frame, 1)[0]
                        received[subs[sid]].append(bytes(frame[13:]))
            finally:
                node.destroy_node()

    bridge = LiveBridge(port=0)
    try:
        bridge.start()
        # started before the nodes: no publisher seen, transient-local by the contract
        assert bridge.durability == {t: 'transient_local' for t in BRIDGED_TOPICS}
        asyncio.run(client(bridge))
    finally:
        bridge.close()
        node_ctx.try_shutdown()
    # every one, in order: decoded, equal to what was published (the bytes may differ from
    # serialize_message's in the CDR padding, which the publisher does not zero)
    for t in BRIDGED_TOPICS:
        cls = type(messages[t][0])
        assert [deserialize_message(p, cls) for p in received[t]] == messages[t], t
    assert dict(bridge.counts) == {t: len(v) for t, v in messages.items()}


def test_a_volatile_publisher_is_served_after_a_switch_to_volatile(rclpy_context):
    """A publisher that offers volatile (``usv_replay``'s, a foreign node's) does not match a
    transient-local subscription: the bridge, started first and so transient-local, gets
    the incompatible-QoS event and re-subscribes volatile; what is published after DDS has
    matched that subscription is served."""
    import time

    import rclpy
    from std_msgs.msg import Float64MultiArray

    bridge = LiveBridge(port=0, topics=(tp.POWER, tp.ODOM))
    node = None
    try:
        bridge.start()
        assert bridge.durability[tp.POWER] == 'transient_local'
        node = rclpy.create_node('live_test_volatile', context=rclpy_context)
        pub = node.create_publisher(Float64MultiArray, tp.POWER, tp.qos_for(tp.POWER))
        assert pub.qos_profile.durability != tp.publisher_qos(tp.POWER).durability
        sent = 0
        while bridge.counts[tp.POWER] == 0:
            assert sent < 3000, bridge.durability  # 60 s at the step below
            pub.publish(Float64MultiArray(data=[float(sent)]))
            sent += 1
            time.sleep(0.02)
        assert bridge.durability == {tp.POWER: 'volatile', tp.ODOM: 'transient_local'}
    finally:
        bridge.close()
        if node is not None:
            node.destroy_node()


def test_close_serves_what_the_subscriptions_still_hold(rclpy_context):
    """Nothing lost on shutdown: a burst the executor cannot keep up with (at 100x real time
    the nodes publish /usv/odom, /obstacles/tracks and /usv/power at 1000 messages per wall
    second each), the bridge closed as soon as the publisher is done: every message of the
    burst is still logged, because ``LiveBridge.close(drain=True)`` (what ``usv_demo`` calls
    once the nodes have ended) first drains the subscriptions.
    The only wait is for the first message (DDS discovery; a 60 s bound that only a failure
    reaches)."""
    import time

    import rclpy
    from std_msgs.msg import Float64MultiArray

    from usv_tools.live import SUBSCRIPTION_DEPTH

    burst = SUBSCRIPTION_DEPTH - 1  # what the bridge's keep-last queue holds
    qos = tp.publisher_qos(tp.POWER)
    qos.depth = SUBSCRIPTION_DEPTH  # the writer keeps the burst for the reliable reader
    bridge = LiveBridge(port=0, topics=(tp.POWER,))
    node = None
    try:
        bridge.start()
        node = rclpy.create_node('live_test_burst', context=rclpy_context)
        pub = node.create_publisher(Float64MultiArray, tp.POWER, qos)
        deadline = time.monotonic() + 60.0
        sent = 0
        while bridge.counts[tp.POWER] == 0:  # matched
            assert time.monotonic() < deadline, 'the bridge never got a first message'
            pub.publish(Float64MultiArray(data=[-1.0]))
            sent += 1
            time.sleep(0.02)
        for i in range(burst):
            pub.publish(Float64MultiArray(data=[float(i)]))
        sent += burst
        queued = sent - bridge.counts[tp.POWER]
    finally:
        bridge.close(drain=True)  # as usv_demo closes it, the nodes done
        if node is not None:
            node.destroy_node()
    assert queued > 0  # the burst was still queued when close began: the case under test
    assert bridge.counts[tp.POWER] == sent
