"""Benchmark: simulator_node's achieved real-time factor, as a real process over DDS.

Run: /tmp/venv/bin/python bench/bench_simulator_node.py [--sim-seconds 300] [--record]

1. ``real_time_factor:=0`` (as fast as possible) for N sim seconds, odom/tracks/power at
   10 Hz, following a straight latched /plan, with this process subscribed to /clock,
   /usv/odom and /obstacles/tracks. Target: >= 20x.
2. ``real_time_factor:=20`` for 60 sim seconds: the node must keep up (>= 19.5x achieved).

The node holds the USV at the start until the plan arrives (after DDS discovery); the
factor is measured here from /clock over N sim seconds after a 10 % warm-up of plan
following: (sim time advanced) / (wall time between the two samples). Uses
$ROS_DOMAIN_ID (default 77) with localhost discovery.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def run(rtf: float, sim_seconds: float, *, record: bool, env: dict[str, str]) -> float:
    """The factor measured here from /clock over ``sim_seconds`` of plan following."""
    import rclpy
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import PointCloud2

    from usv_interfaces_py import convert as cv
    from usv_interfaces_py import topics
    from usv_interfaces_py.scenario import load_scenario

    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    (x0, y0), (x1, y1) = sc.start[:2], sc.goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, 20)

    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('bench_simulator_listener', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    clock: list[tuple[float, float]] = []  # (wall, sim)
    counts = {'odom': 0, 'tracks': 0}
    node.create_subscription(Clock, topics.CLOCK, lambda m: clock.append(
        (time.monotonic(), cv.stamp_to_sec(m.clock))), topics.qos_for(topics.CLOCK))
    node.create_subscription(Odometry, topics.ODOM, lambda m: counts.__setitem__(
        'odom', counts['odom'] + 1), topics.qos_for(topics.ODOM))
    node.create_subscription(PointCloud2, topics.TRACKS, lambda m: counts.__setitem__(
        'tracks', counts['tracks'] + 1), topics.qos_for(topics.TRACKS))
    pub = node.create_publisher(PathMsg, topics.PLAN, topics.qos_for(topics.PLAN))
    tmp = tempfile.mkdtemp(prefix='bench_sim_')
    # the node holds the USV at the start until the plan arrives (after DDS discovery),
    # and runs until this process stops it
    args = ['-p', f'real_time_factor:={rtf}', '-p', 'time_limit:=1.0e6',
            '-p', 'publish_rate:=10.0', '-p', 'wait_for_plan:=1.0e6']
    if record:
        args += ['-p', f'record:={tmp}/bag']
    log = Path(tmp) / 'node.log'

    def spin_until(pred, timeout=60.0) -> None:
        deadline = time.monotonic() + timeout
        while not pred():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(f'node exited {proc.returncode} or timed out:\n'
                                 + log.read_text())
            ex.spin_once(timeout_sec=0.01)

    with log.open('w') as out:
        proc = subprocess.Popen([sys.executable, '-m', 'usv_sim.node', '--ros-args', *args],
                                cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)
        try:
            spin_until(lambda: len(clock) > 0)
            t_p = clock[-1][1]
            # 2.5 m/s (the paper's decelerate mode): 900 m take 360 s, the goal is not reached
            plan = np.column_stack([t_p + f * d / 2.5, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                                    np.zeros(20), np.full(20, 2.5)])
            pub.publish(cv.array_to_path(plan))
            warm = 0.1 * sim_seconds
            spin_until(lambda: clock[-1][1] > t_p + warm)
            w_a, s_a = clock[-1]
            n0 = dict(counts)
            spin_until(lambda: clock[-1][1] >= s_a + sim_seconds)
            w_b, s_b = clock[-1]
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
    text = log.read_text()
    ex.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)
    if proc.returncode != 0:
        raise SystemExit(f'node exited {proc.returncode}:\n{text}')
    if os.environ.get('BENCH_VERBOSE'):
        print(text)
    measured = (s_b - s_a) / (w_b - w_a)
    print(f'  requested {"max" if rtf <= 0 else f"{rtf:g}x"}: {s_b - s_a:.0f} sim s in '
          f'{w_b - w_a:.2f} s wall -> {measured:.1f}x real time (from /clock); received '
          f'{counts["odom"] - n0["odom"]} odom, {counts["tracks"] - n0["tracks"]} tracks')
    return measured


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--sim-seconds', type=float, default=300.0)
    ap.add_argument('--record', action='store_true', help='also record an MCAP bag')
    a = ap.parse_args()
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '77')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['RMW_IMPLEMENTATION'] = 'rmw_fastrtps_cpp'
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE',
                                           'RMW_IMPLEMENTATION')})
    print(f'simulator_node, workspace1, dt 0.05 s, 10 Hz odom/tracks/power'
          f'{", recording" if a.record else ""}:')
    fast = run(0.0, a.sim_seconds, record=a.record, env=env)
    paced = run(20.0, 60.0, record=a.record, env=env)
    ok = fast >= 20.0 and paced >= 19.5
    print(f'as fast as possible: {fast:.1f}x (target >= 20x); asked 20x: {paced:.2f}x '
          f'(target >= 19.5x) -> {"PASS" if ok else "FAIL"}')
    sys.exit(0 if ok else 1)


if __name__ == '__main__':
    main()
