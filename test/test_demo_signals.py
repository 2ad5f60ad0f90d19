"""usv_demo under the signals that stop a run (issue #20): SIGTERM (systemd, docker, CI
timeouts), SIGHUP (a closed terminal) and two SIGINTs 0.3 s apart. Each time both node
processes are gone when usv_demo returns (no orphan to hear the next run on a released
domain), no log holds a traceback, and both bags are complete (rosbags opens them)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.dds  # two rclpy node processes over DDS

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / 'test' / 'data' / 'headon.yaml'
HANG_S = 120.0  # guards against a hang, not a performance requirement


def _children(pid: int) -> list[int]:
    text = Path(f'/proc/{pid}/task/{pid}/children').read_text()
    return [int(p) for p in text.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != 'Z'


def _has_recorded(bag: Path) -> bool:
    """True once a message reached the open bag's file (a flushed chunk), read with the
    ``mcap`` library's stream reader; an open file simply ends early."""
    from mcap.records import Message
    from mcap.stream_reader import StreamReader

    files = list(bag.glob('*.mcap'))
    if not files:
        return False
    try:
        with files[0].open('rb') as f:
            return any(isinstance(r, Message) for r in StreamReader(f).records)
    except Exception:  # the end of an open file: a record cut short
        return False


def _bag_complete(bag: Path) -> bool:
    from rosbags.rosbag2 import Reader

    if 'usv_bag_state' in (bag / 'metadata.yaml').read_text():
        return False
    with Reader(bag) as reader:
        return reader.message_count > 0


@pytest.mark.parametrize('signals, code', [((signal.SIGTERM,), 143), ((signal.SIGHUP,), 129),
                                           ((signal.SIGINT, signal.SIGINT), 130)],
                         ids=['SIGTERM', 'SIGHUP', 'SIGINT-twice'])
def test_demo_stops_its_nodes_on_a_stop_signal(tmp_path, ros_env, signals, code):
    out = tmp_path / 'demo'
    env = {k: v for k, v in ros_env.items() if k != 'ROS_DOMAIN_ID'}  # it reserves its own
    proc = subprocess.Popen([sys.executable, '-m', 'usv_tools.demo', '--scenario', str(SCENARIO),
                             '--out', str(out), '--real-time-factor', '2', '--iterations', '5',
                             '--replan-period', '5'],
                            env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        end = time.monotonic() + HANG_S
        # running: two nodes, the planner past its warm-up and both bags holding messages
        # (a loaded machine may take seconds to discover; a bag with none proves nothing)
        while not (len(_children(proc.pid)) == 2 and (out / 'planner.log').exists()
                   and 'JIT warm-up done' in (out / 'planner.log').read_text()
                   and all(_has_recorded(out / name) for name in ('planner', 'simulator'))):
            assert proc.poll() is None and time.monotonic() < end, proc.communicate()
            time.sleep(0.2)
        nodes = _children(proc.pid)
        for i, sig in enumerate(signals):
            if i:
                time.sleep(0.3)
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=HANG_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, err
    assert not [pid for pid in nodes if _alive(pid)]  # no orphan outlives usv_demo
    assert 'Traceback' not in err, err
    for name in ('planner', 'simulator'):
        log = (out / f'{name}.log').read_text()
        assert 'Traceback' not in log, log[-3000:]
        assert _bag_complete(out / name), (name, log[-3000:], err[-3000:])
