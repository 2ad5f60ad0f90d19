"""A recording killed with SIGKILL loses at most the last flush interval, and is recoverable.

A child process records with :class:`BagRecorder` at a steady rate (no DDS: the
messages are serialised with ``rclpy.serialization``) and appends, after every
write batch, ``monotonic_time odom clock power tracks bytes`` to a side log with
``os.write`` (which survives SIGKILL). The test kills it with SIGKILL, recovers
the bag with :func:`recover_bag` and checks it with two independent readers
(rosbags ``AnyReader`` and mcap + mcap-ros2-support).

The contract checked: every message the child had written ``flush_interval_s``
(1 s) plus a scheduling slack before the kill is in the recovered bag -- nothing
stricter about timing.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock

from usv_interfaces_py import bag, topics
from usv_interfaces_py import convert as cv
from usv_interfaces_py.errors import BagError
from usv_interfaces_py.recording import BAG_STATE_KEY, BagRecorder
from usv_interfaces_py.recovery import recover_bag
from usv_tools import bag_recover

FLUSH_INTERVAL_S = 1.0
SLACK_S = 0.3  # scheduling: the flush thread wakes late, the kill lands late

CHILD = textwrap.dedent('''
    import os, sys, time
    import numpy as np
    from rosgraph_msgs.msg import Clock
    from usv_interfaces_py import convert as cv
    from usv_interfaces_py.recording import BagRecorder

    bag_dir, log_path, big = sys.argv[1], sys.argv[2], sys.argv[3] == 'big'
    rec = BagRecorder(bag_dir, custom_data={'scenario': 'killed'}, flush_interval_s=1.0)
    log = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    cloud = np.ones((2000, 7))  # 56 kB PointCloud2
    n = odom = clock = power = tracks = nbytes = 0
    period = 0.01  # 2 messages every 10 ms: 200 messages/s (+ 10 power/s, + 20 clouds/s)
    t_next = time.monotonic()
    while True:
        t = time.time_ns()
        s = np.array([n, 0.5 * n, 0.01 * n, 5.0, 0.0, 0.01])
        msgs = [('/usv/odom', cv.array_to_odom(s, cv.ns_to_stamp(t))),
                ('/clock', Clock(clock=cv.ns_to_stamp(t)))]
        if n % 10 == 0:
            msgs.append(('/usv/power', cv.power_to_msg(float(n), 2.0 * n)))
        if big and n % 5 == 0:
            msgs.append(('/obstacles/tracks', cv.tracks_to_cloud(cloud, cv.ns_to_stamp(t))))
        for topic, msg in msgs:
            rec.write_msg(topic, msg, t)
        odom += 1
        clock += 1
        power += n % 10 == 0
        tracks += big and n % 5 == 0
        nbytes = os.stat(rec.path / (rec.path.name + '.mcap')).st_size
        line = f'{time.monotonic():.6f} {odom} {clock} {power} {tracks} {nbytes}\\n'
        os.write(log, line.encode())
        if n == 0:
            print('FIRST', flush=True)
        n += 1
        t_next += period
        time.sleep(max(0.0, t_next - time.monotonic()))
''')


def _read_log(path: Path) -> list[tuple[float, dict[str, int], int]]:
    rows = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) != 6:  # a line cut by the kill
            continue
        t, odom, clock, power, tracks, nbytes = parts
        counts = {'/usv/odom': int(odom), '/clock': int(clock), '/usv/power': int(power),
                  '/obstacles/tracks': int(tracks)}
        rows.append((float(t), {k: v for k, v in counts.items() if v}, int(nbytes)))
    return rows


def _counts_anyreader(bag_dir: Path) -> Counter:
    counts: Counter = Counter()
    with AnyReader([bag_dir], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] += 1
        meta_counts = {c.topic: c.msgcount for c in reader.connections}
    assert meta_counts == {t: n for t, n in counts.items()} | {
        t: 0 for t in meta_counts if t not in counts}
    return counts


def _decode_mcap_ros2(bag_dir: Path) -> tuple[Counter, list]:
    (path,) = bag_dir.glob('*.mcap')
    counts: Counter = Counter()
    odom_x = []
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(log_time_order=True):
            counts[channel.topic] += 1
            if channel.topic == '/usv/odom':
                odom_x.append(msg.pose.pose.position.x)
    # The high-level reader too (deprecated in mcap-ros2-support 0.6).
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', DeprecationWarning)
        assert Counter(m.channel.topic for m in read_ros2_messages(str(path))) == counts
    return counts, odom_x


def _run_and_kill(tmp_path: Path, ros_env: dict, *, after_s: float | None = None,
                  after_bytes: int | None = None) -> tuple[Path, list, float]:
    bag_dir, log_path = tmp_path / 'killed', tmp_path / 'child.log'
    proc = subprocess.Popen(
        [sys.executable, '-c', CHILD, str(bag_dir), str(log_path),
         'big' if after_bytes else 'steady'],
        env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().strip()
        assert line == 'FIRST', proc.stderr.read()
        t_first = time.monotonic()
        if after_s is not None:
            time.sleep(max(0.0, t_first + after_s - time.monotonic()))
        else:
            deadline = time.monotonic() + 60
            while (not (rows := _read_log(log_path)) or rows[-1][2] < after_bytes) and \
                    time.monotonic() < deadline:
                time.sleep(0.05)
        t_kill = time.monotonic()  # the child was alive at least until here
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return bag_dir, _read_log(log_path), t_kill


@pytest.mark.parametrize('kill', [0.5, 1.5, 3.0, '5MiB'],
                         ids=['0.5s', '1.5s', '3s', 'after-5MiB'])
def test_sigkill_loses_at_most_the_last_flush_interval(tmp_path, ros_env, kill):
    if kill == '5MiB':
        bag_dir, rows, t_kill = _run_and_kill(tmp_path, ros_env, after_bytes=5 * 2**20)
        assert rows[-1][2] >= 5 * 2**20
    else:
        bag_dir, rows, t_kill = _run_and_kill(tmp_path, ros_env, after_s=kill)

    # What the kill left: the provisional metadata and an MCAP no reader opens.
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['custom_data'][BAG_STATE_KEY] == 'recording'
    with pytest.raises(BagError):
        bag.topic_counts(bag_dir)

    report = recover_bag(bag_dir)
    assert report.recovered and report.stopped in {'no footer', 'truncated'}
    assert report.damaged is not None and report.damaged.stat().st_size == report.bytes_total

    by_anyreader = _counts_anyreader(bag_dir)
    by_mcap_ros2, odom_x = _decode_mcap_ros2(bag_dir)
    assert by_anyreader == by_mcap_ros2 == Counter({t: n for t, n in report.counts.items() if n})
    assert bag.topic_counts(bag_dir) == report.counts

    # Nothing written more than one flush interval (+ slack) before the kill is lost.
    cutoff = t_kill - FLUSH_INTERVAL_S - SLACK_S
    before = [c for t, c, _ in rows if t <= cutoff]
    must_have = before[-1] if before else {}
    final = rows[-1][1]
    for topic, n in must_have.items():
        assert by_anyreader[topic] >= n, (topic, by_anyreader[topic], n)
    for topic in by_anyreader:
        assert by_anyreader[topic] <= final.get(topic, 0) + 1  # + a write not yet logged
    # The recovered odometry is the first k messages, in order, intact.
    assert odom_x == [float(i) for i in range(len(odom_x))]
    odom = [msg for _, _, _, msg in bag.read_messages(bag_dir, topics=['/usv/odom'])]
    assert [cv.odom_to_array(m)[0] for m in odom] == odom_x

    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == report.message_count
    assert meta['custom_data'] == {'scenario': 'killed', BAG_STATE_KEY: 'recovered'}
    qos = {t['topic_metadata']['name']: t['topic_metadata'] for t in
           meta['topics_with_message_count']}
    if '/clock' in qos:
        assert qos['/clock']['offered_qos_profiles'][0]['reliability'] == 'best_effort'
        jazzy = get_typestore(Stores.ROS2_JAZZY)
        assert qos['/usv/odom']['type_description_hash'] == jazzy.hash_rihs01(
            'nav_msgs/msg/Odometry')

    lost = sum(final.values()) - report.message_count
    print(f'\nkill {kill}: written {sum(final.values())} (logged), recovered '
          f'{report.message_count}, lost {lost}; file {report.bytes_total} B, '
          f'{report.bytes_total - report.bytes_read} B after the last complete record')

    # A second run finds the bag complete and leaves it alone.
    again = recover_bag(bag_dir)
    assert not again.recovered and again.counts == report.counts


def _snapshot(bag_dir: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(bag_dir.iterdir())}


def test_complete_bag_is_left_untouched(tmp_path, capsys):
    bag_dir = tmp_path / 'clean'
    with BagRecorder(bag_dir) as rec:
        for i in range(5):
            rec.write_msg(topics.CLOCK, Clock(clock=cv.ns_to_stamp(i)), i)
    before = _snapshot(bag_dir)
    report = recover_bag(bag_dir)
    assert not report.recovered and report.damaged is None
    assert report.counts == {topics.CLOCK: 5}
    assert _snapshot(bag_dir) == before

    assert bag_recover.main([str(bag_dir)]) == 0
    out, err = capsys.readouterr()
    assert out == f'{topics.CLOCK} 5\n' and 'left untouched' in err
    assert _snapshot(bag_dir) == before


def test_cli_refuses_what_is_not_a_bag(tmp_path, capsys):
    assert bag_recover.main([str(tmp_path / 'missing')]) == 2
    (tmp_path / 'empty_dir').mkdir()
    assert bag_recover.main([str(tmp_path / 'empty_dir')]) == 2
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'junk.mcap').write_bytes(b'not an mcap file at all')
    assert bag_recover.main([str(tmp_path / 'junk')]) == 2
    out, err = capsys.readouterr()
    assert out == '' and len(err.splitlines()) == 3


@pytest.mark.parametrize('metadata', ['provisional', 'missing'])
def test_cli_recovers_a_cut_file(tmp_path, capsys, metadata):
    """A file cut inside a chunk: the chunks before it survive, the CLI reports them.

    ``missing``: a bag from before metadata.yaml was written at open.
    """
    bag_dir = tmp_path / 'cut'
    rec = BagRecorder(bag_dir, flush_interval_s=1000.0)
    (mcap_path,) = bag_dir.glob('*.mcap')
    for i in range(10):
        rec.write_msg(topics.POWER, cv.power_to_msg(float(i), 0.0), i)
    rec._flush_locked()  # one chunk with 10 messages
    size_1 = mcap_path.stat().st_size
    for i in range(10, 20):
        rec.write_msg(topics.POWER, cv.power_to_msg(float(i), 0.0), i)
    rec._flush_locked()  # and one with the next 10
    data = mcap_path.read_bytes()[:(size_1 + mcap_path.stat().st_size) // 2]
    provisional = (bag_dir / 'metadata.yaml').read_text()
    rec.close()
    # As if killed while the second chunk was being written.
    mcap_path.write_bytes(data)
    if metadata == 'provisional':
        (bag_dir / 'metadata.yaml').write_text(provisional)
    else:
        (bag_dir / 'metadata.yaml').unlink()
    assert bag_recover.main([str(bag_dir)]) == 0
    out, err = capsys.readouterr()
    assert out == f'{topics.POWER} 10\n' and 'recovered 10 messages' in err and 'truncated' in err
    assert [list(m.data)[0] for _, _, _, m in bag.read_messages(bag_dir)] == list(range(10))
    assert (bag_dir / f'{mcap_path.name}.damaged').read_bytes() == data


def test_empty_file_recovers_to_an_empty_bag(tmp_path):
    """What the old recorder left when killed in its first seconds: a 0-byte MCAP."""
    bag_dir = tmp_path / 'empty'
    bag_dir.mkdir()
    (bag_dir / 'empty.mcap').write_bytes(b'')
    report = recover_bag(bag_dir)
    assert report.recovered and report.counts == {} and report.stopped == 'truncated'
    assert _counts_anyreader(bag_dir) == Counter()
    assert _decode_mcap_ros2(bag_dir) == (Counter(), [])
    assert (bag_dir / 'empty.mcap.damaged').read_bytes() == b''


def _flush_threads() -> int:
    return sum(t.name == 'usv-bag-flush' for t in threading.enumerate())


def test_metadata_at_open_and_quiet_topic_flushed(tmp_path):
    threads_before = _flush_threads()
    bag_dir = tmp_path / 'quiet'
    rec = BagRecorder(bag_dir, custom_data={'k': 'v'}, flush_interval_s=0.2)
    assert _flush_threads() == threads_before + 1
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['message_count'] == 0
    assert meta['topics_with_message_count'] == []
    assert meta['custom_data'] == {'k': 'v', BAG_STATE_KEY: 'recording'}
    (mcap_path,) = bag_dir.glob('*.mcap')
    assert meta['relative_file_paths'] == [mcap_path.name]
    assert mcap_path.read_bytes().startswith(b'\x89MCAP0\r\n')  # the header is on disk

    # One message on a quiet topic reaches the file within the interval (+ slack),
    # flushed by the timer thread: no further write comes to trigger it.
    rec.write_msg(topics.CLOCK, Clock(clock=cv.ns_to_stamp(7)), 7)
    deadline = time.monotonic() + 0.2 + 1.0
    found = []
    while not found and time.monotonic() < deadline:
        time.sleep(0.05)
        try:
            with mcap_path.open('rb') as f:
                for r in StreamReader(f).records:
                    if type(r).__name__ == 'Message':
                        found.append(r)
        except Exception:  # the open file has no footer yet
            pass
    assert len(found) == 1 and found[0].log_time == 7
    rec.close()
    assert _flush_threads() == threads_before
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['custom_data'] == {'k': 'v'} and meta['message_count'] == 1


def test_flush_interval_is_checked():
    from usv_interfaces_py.errors import RecorderError

    with pytest.raises(RecorderError, match='flush_interval_s'):
        BagRecorder('/nonexistent/never', flush_interval_s=0)
    with pytest.raises(RecorderError, match='reserved'):
        BagRecorder('/nonexistent/never', custom_data={BAG_STATE_KEY: 'x'})


def test_many_flushes_stay_readable(tmp_path):
    """A short interval gives many small chunks; the closed bag reads back whole."""
    bag_dir = tmp_path / 'many'
    with BagRecorder(bag_dir, flush_interval_s=0.01) as rec:
        for i in range(300):
            rec.write_msg(topics.ODOM, cv.array_to_odom(np.full(6, float(i)),
                                                       cv.ns_to_stamp(i)), i)
            if i % 30 == 0:
                time.sleep(0.02)
    with next(bag_dir.glob('*.mcap')).open('rb') as f:
        assert len(make_reader(f).get_summary().chunk_indexes) >= 10
    assert _counts_anyreader(bag_dir) == Counter({topics.ODOM: 300})
    assert os.path.exists(bag_dir / 'metadata.yaml')
