"""MCAP recording: write with BagRecorder, read back with independent readers.

mcap-ros2-support's ``DecoderFactory`` decodes with its own CDR decoder from
the schema stored in the file, so it checks the bag independently of rosbags
and rclpy.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosgraph_msgs.msg import Clock

from usv_interfaces_py import bag, topics
from usv_interfaces_py import convert as cv
from usv_interfaces_py.errors import BagError, RecorderError
from usv_interfaces_py.recording import BagRecorder, msg_type_name


def mcap_file(bag_dir: Path) -> Path:
    (path,) = bag_dir.glob('*.mcap')
    return path


class Decoded(NamedTuple):
    schema: Any
    channel: Any
    log_time_ns: int
    ros_msg: Any


def read_independently(bag_dir: Path) -> list[Decoded]:
    """Decode every message with mcap + mcap-ros2-support only (log-time order).

    ``mcap_ros2.reader.read_ros2_messages`` does the same but is deprecated in
    mcap-ros2-support 0.6 in favour of this form.
    """
    with mcap_file(bag_dir).open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [Decoded(schema, channel, message.log_time, msg)
                for schema, channel, message, msg in reader.iter_decoded_messages(
                    log_time_order=True)]


def assert_complete(bag_dir: Path, expected_count: int) -> None:
    """metadata.yaml as rosbag2 expects it, and an MCAP file with summary and footer."""
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9
    assert meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == [mcap_file(bag_dir).name]
    assert meta['message_count'] == expected_count
    with mcap_file(bag_dir).open('rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == expected_count
    assert len(read_independently(bag_dir)) == expected_count


def _record_mixed(bag_dir: Path) -> dict:
    odom_states = [np.array([i, 2.0 * i, 0.1 * i, 5.0, 0.0, 0.01]) for i in range(4)]
    tracks = np.array([[100.0, 50.0, -3.0, 1.0, 80.0, 12.0, 3.0],
                       [-40.0, 10.0, 2.5, 2.5, 30.0, 6.0, 9.0]])
    plan = np.array([[0.0, 0.0, 0.0, 0.0, 5.0], [2.0, 10.0, 0.0, 0.0, 5.0],
                     [3.5, 17.5, 0.0, 0.0, 5.0]])
    with BagRecorder(bag_dir, custom_data={'scenario': 'unit'}) as rec:
        for i, s in enumerate(odom_states):
            t = 1_000_000_000 + i * 100_000_000
            rec.write_msg(topics.ODOM, cv.array_to_odom(s, cv.ns_to_stamp(t)), t)
        rec.write_msg(topics.TRACKS, cv.tracks_to_cloud(tracks, cv.ns_to_stamp(5)), 1_050_000_000)
        rec.write_msg(topics.PLAN, cv.array_to_path(plan), 1_200_000_000)
        rec.write_msg(topics.CLOCK, Clock(clock=cv.ns_to_stamp(7)), 1_000_000_007)
        rec.write_msg(topics.POWER, cv.power_to_msg(250.0, 1e4), 1_300_000_000)
        assert rec.counts == {topics.ODOM: 4, topics.TRACKS: 1, topics.PLAN: 1, topics.CLOCK: 1,
                              topics.POWER: 1}
    return {'odom': odom_states, 'tracks': tracks, 'plan': plan}


def test_record_and_read_with_mcap_ros2(tmp_path):
    bag_dir = tmp_path / 'mixed'
    truth = _record_mixed(bag_dir)
    assert_complete(bag_dir, 8)

    msgs = read_independently(bag_dir)
    assert [m.log_time_ns for m in msgs] == sorted(m.log_time_ns for m in msgs)
    by_topic: dict[str, list] = {}
    for m in msgs:
        by_topic.setdefault(m.channel.topic, []).append(m)
    assert {t: len(v) for t, v in by_topic.items()} == {
        topics.ODOM: 4, topics.TRACKS: 1, topics.PLAN: 1, topics.CLOCK: 1, topics.POWER: 1}
    for topic, ms in by_topic.items():
        assert ms[0].schema.name == topics.TOPIC_TYPES[topic]

    for m, state in zip(by_topic[topics.ODOM], truth['odom'], strict=True):
        o = m.ros_msg
        assert (o.pose.pose.position.x, o.pose.pose.position.y) == (state[0], state[1])
        assert o.twist.twist.linear.x == 5.0 and o.child_frame_id == 'base_link'
    cloud = by_topic[topics.TRACKS][0].ros_msg
    assert cloud.width == 2 and [f.name for f in cloud.fields] == list(cv.TRACK_FIELDS)
    raw = np.frombuffer(bytes(cloud.data), dtype='<f4').reshape(2, 7)
    np.testing.assert_array_equal(raw, truth['tracks'].astype(np.float32))
    path = by_topic[topics.PLAN][0].ros_msg
    assert [p.header.stamp.sec + p.header.stamp.nanosec * 1e-9 for p in path.poses] == [0, 2, 3.5]
    assert [p.pose.position.x for p in path.poses] == [0.0, 10.0, 17.5]
    assert list(by_topic[topics.POWER][0].ros_msg.data) == [250.0, 1e4]

    # Offered QoS is stored as rosbag2 does, so replay can latch /plan.
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
           for t in meta['topics_with_message_count']}
    assert qos[topics.PLAN]['durability'] == 'transient_local' and qos[topics.PLAN]['depth'] == 1
    assert qos[topics.CLOCK]['reliability'] == 'best_effort'
    assert qos[topics.ODOM]['reliability'] == 'reliable'
    # what the simulator's odom publisher offers (topics.publisher_qos, issue #21)
    assert qos[topics.ODOM]['durability'] == 'transient_local' and qos[topics.ODOM]['depth'] == 10
    assert meta['custom_data'] == {'scenario': 'unit'}
    assert all(t['topic_metadata']['type_description_hash'].startswith('RIHS01_')
               for t in meta['topics_with_message_count'])


def test_read_back_with_bag_module(tmp_path):
    bag_dir = tmp_path / 'mixed'
    truth = _record_mixed(bag_dir)
    assert bag.topic_counts(bag_dir) == {topics.ODOM: 4, topics.TRACKS: 1, topics.PLAN: 1,
                                         topics.CLOCK: 1, topics.POWER: 1}
    assert bag.topic_types(bag_dir)[topics.TRACKS] == 'sensor_msgs/msg/PointCloud2'
    odom = [(t, msg) for _, _, t, msg in bag.read_messages(bag_dir, topics=[topics.ODOM])]
    assert [t for t, _ in odom] == [1_000_000_000 + i * 100_000_000 for i in range(4)]
    for (_, msg), state in zip(odom, truth['odom'], strict=True):
        np.testing.assert_allclose(cv.odom_to_array(msg), state, atol=1e-12)
    ((_, _, _, cloud),) = bag.read_messages(bag_dir, topics={topics.TRACKS})
    np.testing.assert_array_equal(cv.cloud_to_tracks(cloud), truth['tracks'])
    ((_, _, _, path),) = bag.read_messages(bag_dir, topics={topics.PLAN})
    np.testing.assert_allclose(cv.path_to_array(path), truth['plan'], atol=1e-9)
    assert list(bag.read_messages(bag_dir, topics=['/nothing'])) == []


def test_raw_bytes_are_written_unchanged(tmp_path):
    from rclpy.serialization import serialize_message

    data = serialize_message(cv.goal_to_pose_stamped(1.0, 2.0, cv.ns_to_stamp(3)))
    with BagRecorder(tmp_path / 'raw') as rec:
        assert rec.write(topics.GOAL, 'geometry_msgs/PoseStamped', data, 42)
    ((topic, msg_type, t_ns, got),) = bag.read_raw(tmp_path / 'raw')
    assert (topic, msg_type, t_ns, bytes(got)) == (topics.GOAL, 'geometry_msgs/msg/PoseStamped',
                                                   42, data)


def test_close_is_idempotent_and_late_writes_are_dropped(tmp_path):
    rec = BagRecorder(tmp_path / 'b')
    rec.write_msg(topics.CLOCK, Clock(), 1)
    rec.close()
    rec.close()
    assert rec.closed
    assert rec.write_msg(topics.CLOCK, Clock(), 2) is False
    assert rec.dropped == 1
    assert_complete(tmp_path / 'b', 1)


def test_errors_are_specific(tmp_path):
    (tmp_path / 'exists').mkdir()
    with pytest.raises(RecorderError, match='choose a new directory'):
        BagRecorder(tmp_path / 'exists')
    with BagRecorder(tmp_path / 'b') as rec:
        rec.write_msg(topics.CLOCK, Clock(), 1)
        with pytest.raises(RecorderError, match='already recorded as rosgraph_msgs/msg/Clock'):
            rec.write_msg(topics.CLOCK, cv.power_to_msg(1, 2), 2)
        with pytest.raises(RecorderError, match='not in the recorder typestore'):
            rec.write('/x', 'my_msgs/msg/Unknown', b'', 3)
    with pytest.raises(BagError, match='does not exist'):
        bag.topic_counts(tmp_path / 'missing')
    with pytest.raises(BagError, match='cannot import'):
        bag.message_class('no_such_pkg/msg/Thing')
    assert msg_type_name(Clock) == msg_type_name(Clock()) == 'rosgraph_msgs/msg/Clock'


def test_context_manager_closes_on_exception(tmp_path):
    with pytest.raises(RuntimeError), BagRecorder(tmp_path / 'b') as rec:
        rec.write_msg(topics.CLOCK, Clock(), 1)
        raise RuntimeError
    assert_complete(tmp_path / 'b', 1)


def test_thread_safe_writes(tmp_path):
    n_threads, per_thread = 8, 300
    rec = BagRecorder(tmp_path / 'threads')
    barrier = threading.Barrier(n_threads)

    def work(k: int) -> None:
        barrier.wait()
        for i in range(per_thread):
            t = (k * per_thread + i) * 1000
            rec.write_msg(f'/thread_{k}', Clock(clock=cv.ns_to_stamp(t)), t)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(n_threads)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    rec.close()
    assert_complete(tmp_path / 'threads', n_threads * per_thread)
    assert bag.topic_counts(tmp_path / 'threads') == {f'/thread_{k}': per_thread
                                                      for k in range(n_threads)}
    for m in read_independently(tmp_path / 'threads'):
        stamp = m.ros_msg.clock
        assert stamp.sec * 1_000_000_000 + stamp.nanosec == m.log_time_ns


# --- killed by a signal ----------------------------------------------------------------
CHILD = textwrap.dedent('''
    import faulthandler, signal, sys, time
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # a hang can be diagnosed
    # A child started from a background job inherits SIGINT ignored (Python then keeps
    # SIG_IGN, and install_shutdown_handlers rightly respects it); this test is about a
    # process that Ctrl-C would stop, so give it Python's default SIGINT handler.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from rosgraph_msgs.msg import Clock
    from usv_interfaces_py import convert as cv
    from usv_interfaces_py.recording import BagRecorder, install_shutdown_handlers

    import numpy as np
    rec = BagRecorder(sys.argv[1])
    install_shutdown_handlers(rec)
    big = np.ones((2000, 7))  # 56 kB clouds: the bag spans several 1 MiB MCAP chunks
    n = 0
    try:
        while True:
            t = 1_000_000 * n
            rec.write_msg('/clock', Clock(clock=cv.ns_to_stamp(t)), t)
            rec.write_msg('/usv/power', cv.power_to_msg(float(n), 2.0 * n), t)
            if n % 10 == 0:
                rec.write_msg('/obstacles/tracks', cv.tracks_to_cloud(big, cv.ns_to_stamp(t)), t)
            n += 1
            if n == 50:
                print('READY', flush=True)
            if n % 10 == 0:
                time.sleep(0.001)
    finally:
        print('WRITTEN', sum(rec.counts.values()) if rec.closed else -1, flush=True)
''')


@pytest.mark.parametrize(('sig', 'expected_rc'), [(signal.SIGTERM, 128 + signal.SIGTERM),
                                                  (signal.SIGINT, -signal.SIGINT)])
def test_bag_complete_after_signal(tmp_path, ros_env, sig, expected_rc):
    bag_dir = tmp_path / 'killed'
    proc = subprocess.Popen([sys.executable, '-c', CHILD, str(bag_dir)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'READY'
        time.sleep(0.3)  # keep writing for a while
        proc.send_signal(sig)
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGUSR1)  # every thread's stack to stderr, then fail
            time.sleep(1.0)
            proc.kill()
            out, err = proc.communicate(timeout=10)
            pytest.fail(f'the child did not exit within 30 s of {sig.name}; its threads:\n{err}')
    finally:
        if proc.poll() is None:
            proc.kill()
    # SIGINT: KeyboardInterrupt reaches the top, Python re-raises SIGINT (rc -2).
    assert proc.returncode == expected_rc, err
    written = int(out.split('WRITTEN')[1].split()[0])
    assert written > 100  # the recorder kept writing and was closed by the handler
    assert_complete(bag_dir, written)
    counts = bag.topic_counts(bag_dir)
    assert counts['/obstacles/tracks'] >= 20
    with (mcap_file(bag_dir)).open('rb') as f:
        assert len(make_reader(f).get_summary().chunk_indexes) > 1
    assert counts['/clock'] - counts['/usv/power'] in (0, 1)  # signal between the two writes
    power = [m.ros_msg for m in read_independently(bag_dir) if m.channel.topic == '/usv/power']
    assert list(power[-1].data) == [len(power) - 1.0, 2.0 * (len(power) - 1)]
