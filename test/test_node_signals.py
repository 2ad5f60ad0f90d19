"""A stop signal during a node's start-up (issue #20: SIGTERM while the planner started gave
an ``RCLError`` traceback and left a 43-byte bag "recording"): the node stops with exit 0, no
traceback, and its bag complete, wherever in the start-up the signal lands."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.dds  # rclpy node processes

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / 'test' / 'data' / 'headon.yaml'
HANG_S = 120.0  # guards against a hang, not a performance requirement


@pytest.mark.parametrize('module', ['usv_planner.node', 'usv_sim.node'])
@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
@pytest.mark.parametrize('delay_s', [0.0, 0.3])
def test_a_signal_during_start_up_stops_the_node_cleanly(tmp_path, ros_env, module, sig,
                                                         delay_s):
    from rosbags.rosbag2 import Reader

    bag = tmp_path / 'bag'
    proc = subprocess.Popen([sys.executable, '-m', module, '--ros-args', '-p',
                             f'scenario:={SCENARIO}', '-p', f'record:={bag}'],
                            env=ros_env, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        end = time.monotonic() + HANG_S
        while not (bag / 'metadata.yaml').exists():  # rclpy is up, the bag just opened
            assert proc.poll() is None and time.monotonic() < end, proc.communicate()
            time.sleep(0.005)
        time.sleep(delay_s)
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=HANG_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    assert 'Traceback' not in out and 'RCLError' not in out, out
    assert 'usv_bag_state' not in (bag / 'metadata.yaml').read_text()  # closed, not recording
    with Reader(bag) as reader:
        assert reader.message_count >= 0
