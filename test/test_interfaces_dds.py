"""Real DDS on localhost (Fast DDS, per-run ROS_DOMAIN_ID from conftest).

* raw-subscription recording: the CDR bytes in the bag are exactly what was published;
* the transient-local QoS of /plan reaches a late joiner;
* the node shutdown pattern in recording.py's docstring: rclpy's own SIGINT/SIGTERM
  handling, ``spin_until_shutdown`` and ``finally: recorder.close()`` leave a complete
  bag and exit code 0.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from usv_interfaces_py import bag, topics
from usv_interfaces_py import convert as cv
from usv_interfaces_py.recording import BagRecorder, record_subscription

pytestmark = pytest.mark.dds  # rclpy nodes over DDS

TIMEOUT_S = 20.0
ODOM_CDR_PADDING = {34, 35}


def spin_until(executor, predicate, timeout=TIMEOUT_S) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def decoded(bag_dir: Path) -> list:
    (path,) = bag_dir.glob('*.mcap')
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(channel.topic, msg) for _, channel, _, msg in reader.iter_decoded_messages()]


def test_raw_subscription_records_published_bytes(rclpy_context, tmp_path):
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import PointCloud2

    pub_node = rclpy.create_node('iface_test_pub', context=rclpy_context)
    rec_node = rclpy.create_node('iface_test_recorder', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(pub_node)
    executor.add_node(rec_node)
    bag_dir = tmp_path / 'dds'
    recorder = BagRecorder(bag_dir)
    try:
        record_subscription(rec_node, recorder, topics.ODOM, 'nav_msgs/msg/Odometry',
                            topics.qos_for(topics.ODOM))
        record_subscription(rec_node, recorder, topics.TRACKS, PointCloud2,
                            topics.qos_for(topics.TRACKS))
        odom_pub = pub_node.create_publisher(Odometry, topics.ODOM, topics.qos_for(topics.ODOM))
        track_pub = pub_node.create_publisher(PointCloud2, topics.TRACKS,
                                              topics.qos_for(topics.TRACKS))
        assert spin_until(executor, lambda: odom_pub.get_subscription_count() > 0
                          and track_pub.get_subscription_count() > 0)
        sent_odom, sent_tracks = [], []
        tracks = np.array([[10.0, 20.0, 1.0, -1.0, 50.0, 9.0, 4.0]])
        for i in range(20):
            stamp = cv.ns_to_stamp(i * 50_000_000)
            odom = cv.array_to_odom([i, -i, 0.1, 5.0, 0.0, 0.0], stamp)
            cloud = cv.tracks_to_cloud(tracks + i, stamp)
            odom_pub.publish(odom)
            track_pub.publish(cloud)
            sent_odom.append(serialize_message(odom))
            sent_tracks.append(cloud)
            # Lock-step: a keep-last-10 reader drops its oldest samples if it falls behind.
            assert spin_until(executor, lambda n=i + 1: recorder.counts.get(topics.ODOM, 0) == n
                              and recorder.counts.get(topics.TRACKS, 0) == n)
    finally:
        executor.shutdown()
        pub_node.destroy_node()
        rec_node.destroy_node()
        recorder.close()

    raw = [bytes(d) for t, _, _, d in bag.read_raw(bag_dir) if t == topics.ODOM]
    # The bag holds the bytes DDS delivered. They equal our own serialisation except
    # in CDR alignment padding, which rclpy's serialize_message leaves uninitialised:
    # for Odometry, bytes 34-35 (after child_frame_id 'base_link', before the pose).
    assert len(raw) == len(sent_odom)
    for got, sent in zip(raw, sent_odom, strict=True):
        assert len(got) == len(sent)
        assert {j for j in range(len(got)) if got[j] != sent[j]} <= ODOM_CDR_PADDING
        assert deserialize_message(got, Odometry) == deserialize_message(sent, Odometry)
    msgs = decoded(bag_dir)
    odom_x = [m.pose.pose.position.x for t, m in msgs if t == topics.ODOM]
    assert odom_x == [float(i) for i in range(20)]
    clouds = [msg for _, _, _, msg in bag.read_messages(bag_dir, [topics.TRACKS])]
    for got, sent in zip(clouds, sent_tracks, strict=True):
        np.testing.assert_array_equal(cv.cloud_to_tracks(got), cv.cloud_to_tracks(sent))
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())
    assert meta['rosbag2_bagfile_information']['message_count'] == 40


def test_latched_plan_reaches_late_joiner(rclpy_context):
    import rclpy
    from nav_msgs.msg import Path as PathMsg
    from rclpy.executors import SingleThreadedExecutor

    rows = np.array([[0.0, 0.0, 0.0, 0.0, 5.0], [2.0, 10.0, 0.0, 0.0, 5.0]])
    planner = rclpy.create_node('iface_test_planner', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(planner)
    late = None
    try:
        pub = planner.create_publisher(PathMsg, topics.PLAN, topics.qos_for(topics.PLAN))
        pub.publish(cv.array_to_path(np.array([[0.0, 9.0, 9.0, 0.0, 0.0]])))
        pub.publish(cv.array_to_path(rows))  # depth 1: only this one is kept
        executor.spin_once(timeout_sec=0.1)
        late = rclpy.create_node('iface_test_late_sim', context=rclpy_context)
        executor.add_node(late)
        got = []
        late.create_subscription(PathMsg, topics.PLAN, got.append, topics.qos_for(topics.PLAN))
        assert spin_until(executor, lambda: len(got) >= 1)
        executor.spin_once(timeout_sec=0.3)
        assert len(got) == 1
        np.testing.assert_allclose(cv.path_to_array(got[0]), rows, atol=1e-9)
    finally:
        executor.shutdown()
        planner.destroy_node()
        if late is not None:
            late.destroy_node()


NODE_CHILD = textwrap.dedent('''
    import sys
    import rclpy
    from rosgraph_msgs.msg import Clock
    from usv_interfaces_py import convert as cv, topics
    from usv_interfaces_py.recording import BagRecorder, record_subscription
    from usv_interfaces_py.spin import spin_until_shutdown

    rclpy.init()  # rclpy 7.1 (Jazzy): init() returns None, not a context manager
    node = rclpy.create_node('iface_test_signal_node')
    recorder = BagRecorder(sys.argv[1])
    try:
        record_subscription(node, recorder, topics.CLOCK, Clock, topics.qos_for(topics.CLOCK))
        pub = node.create_publisher(Clock, topics.CLOCK, topics.qos_for(topics.CLOCK))
        n = [0]
        def tick():
            n[0] += 1
            pub.publish(Clock(clock=cv.ns_to_stamp(n[0])))
            if recorder.counts.get(topics.CLOCK, 0) == 10:
                print('READY', flush=True)
        node.create_timer(0.01, tick)
        spin_until_shutdown(node)
    finally:
        recorder.close()
        print('WRITTEN', sum(recorder.counts.values()), flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
''')


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_node_pattern_closes_bag_on_signal(tmp_path, ros_env, sig):
    bag_dir = tmp_path / 'node'
    proc = subprocess.Popen([sys.executable, '-c', NODE_CHILD, str(bag_dir)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'READY', proc.stderr.read()
        time.sleep(0.2)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    written = int(out.split('WRITTEN')[1].split()[0])
    assert written >= 10
    assert bag.topic_counts(bag_dir) == {topics.CLOCK: written}
    msgs = decoded(bag_dir)
    assert len(msgs) == written
    stamps = [m.clock.nanosec for _, m in msgs]
    assert stamps == sorted(stamps)
