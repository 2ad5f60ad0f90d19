"""Benchmark: simulator_node's achieved real-time factor, as a real process over DDS.

Run: /tmp/venv/bin/python bench/bench_simulator_node.py [--sim-seconds 300] [--record]

1. ``real_time_factor:=0`` (as fast as possible) for N sim seconds, odom/tracks/power at
   10 Hz, following a straight latched /plan, with this process subscribed to /clock,
   /usv/odom and /obstacles/tracks. Target: >= 20x.
2. ``real_time_factor:=20`` for 60 sim seconds: the node must keep up (>= 19.5x achieved).

The factor is measured here, from /clock: (last sim time - first) / (wall between them), and
also reported by the node itself at the finish. Uses its own ROS_DOMAIN_ID (default 77, or
$ROS_DOMAIN_ID) with localhost discovery.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def run(rtf: float, sim_seconds: float, *, record: bool, env: dict[str, str]) -> tuple[float,
                                                                                          float]:
    """(factor measured from /clock here, factor the node reports)."""
    import rclpy
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import PointCloud2

    from usv_interfaces_py import convert as cv
    from usv_interfaces_py import topics
    from usv_planner.scenario import load_scenario

    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    (x0, y0), (x1, y1) = sc.start[:2], sc.goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, 20)
    # 2.5 m/s (the paper's decelerate mode): 900 m take 360 s, so the goal is not reached
    # within the default 300 s and the run lasts its full length
    plan = np.column_stack([f * d / 2.5, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                            np.zeros(20), np.full(20, 2.5)])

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
    pub = node.create_publisher(PathMsg, topics.PLAN,
                                topics.qos_for(topics.PLAN))
    pub.publish(cv.array_to_path(plan))
    tmp = tempfile.mkdtemp(prefix='bench_sim_')
    args = ['-p', f'real_time_factor:={rtf}', '-p', f'time_limit:={sim_seconds}',
            '-p', 'publish_rate:=10.0', '-p', 'wait_for_plan:=5.0']
    if record:
        args += ['-p', f'record:={tmp}/bag']
    log = Path(tmp) / 'node.log'
    with log.open('w') as out:
        proc = subprocess.Popen([sys.executable, '-m', 'usv_sim.node', '--ros-args', *args],
                                cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)
        try:
            while proc.poll() is None:
                ex.spin_once(timeout_sec=0.01)
            for _ in range(20):
                ex.spin_once(timeout_sec=0.01)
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
    reported = float(m.group(1)) if (m := re.search(r'([\d.]+)x real time:', text)) else math.nan
    # skip the first fifth of the run (discovery, JIT cache load, catching up) when measuring
    steady = [(w, s) for w, s in clock if s >= 0.2 * sim_seconds]
    (w_a, s_a), (w_b, s_b) = steady[0], steady[-1]
    measured = (s_b - s_a) / (w_b - w_a)
    print(f'  requested {"max" if rtf <= 0 else f"{rtf:g}x"}: {s_b - s_a:.0f} sim s in '
          f'{w_b - w_a:.2f} s wall -> {measured:.1f}x measured from /clock, node reports '
          f'{reported:.1f}x; received {counts["odom"]} odom, {counts["tracks"]} tracks')
    return measured, reported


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
    fast, _ = run(0.0, a.sim_seconds, record=a.record, env=env)
    paced, _ = run(20.0, 60.0, record=a.record, env=env)
    ok = fast >= 20.0 and paced >= 19.5
    print(f'as fast as possible: {fast:.1f}x (target >= 20x); asked 20x: {paced:.2f}x '
          f'(target >= 19.5x) -> {"PASS" if ok else "FAIL"}')
    sys.exit(0 if ok else 1)


if __name__ == '__main__':
    main()
