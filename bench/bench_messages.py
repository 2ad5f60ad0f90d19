"""What one per-tick message costs the nodes' Python, side by side in one run: building it as
an rclpy message and serialising it (``usv_interfaces_py.convert`` + ``serialize_message``)
against writing its CDR bytes directly (``usv_interfaces_py.cdr``), and reading it back
(``deserialize_message`` + ``convert``) against the planner's fast path (``cdr.decode_*``);
and the simulator's ``/scene/markers`` built from scratch against a kept ``markers.Scene``.

    .venv/bin/python bench/bench_messages.py [--repeats 5] [--n 3000]

Prints the median over ``--repeats`` of the mean time per message [us] (scene: per array
[ms]) and the ratio, the two ways interleaved. No DDS: this is the Python work only.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _per_call(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeats', type=int, default=5, help='repeats, median taken (default 5)')
    ap.add_argument('--n', type=int, default=3000, help='messages per repeat (default 3000)')
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.n < 1:
        ap.error('--repeats and --n must be >= 1')

    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import PointCloud2

    from usv_interfaces_py import cdr
    from usv_interfaces_py import convert as cv
    from usv_interfaces_py.markers import Scene, scene_markers
    from usv_interfaces_py.scenario import load_scenario

    rng = np.random.default_rng(0)
    state = rng.normal(size=6) * 100.0
    tracks = rng.normal(size=(4, 7)) * 1000.0  # workspace 1's four vessels
    t_ns = 1_234_500_000_000
    stamp = cv.ns_to_stamp(t_ns)
    odom_bytes = serialize_message(cv.array_to_odom(state, stamp))
    tracks_bytes = serialize_message(cv.tracks_to_cloud(tracks, stamp))
    pairs = {
        'clock, write': (lambda: serialize_message(Clock(clock=cv.ns_to_stamp(t_ns))),
                         lambda: cdr.clock_cdr(t_ns)),
        'odometry, write': (lambda: serialize_message(cv.array_to_odom(state, stamp)),
                            lambda: cdr.odom_cdr(state, t_ns, frame_id='map',
                                                 child_frame_id='base_link')),
        'tracks (4 vessels), write': (
            lambda: serialize_message(cv.tracks_to_cloud(tracks, stamp)),
            lambda: cdr.tracks_cdr(tracks, t_ns, frame_id='map')),
        'power, write': (lambda: serialize_message(cv.power_to_msg(1.0, 2.0)),
                         lambda: cdr.power_cdr(1.0, 2.0)),
        'odometry, read': (lambda: cv.odom_to_array(deserialize_message(odom_bytes, Odometry)),
                           lambda: cdr.decode_odom(odom_bytes)),
        'tracks (4 vessels), read': (
            lambda: cv.cloud_to_tracks(deserialize_message(tracks_bytes, PointCloud2)),
            lambda: cdr.decode_cloud(tracks_bytes, cv.TRACK_FIELDS)),
    }
    print(f'{args.n} messages x {args.repeats} repeats, median of the mean per message\n')
    print('| message | rclpy message + convert [us] | cdr [us] | ratio |')
    print('|---|---|---|---|')
    for name, (slow, fast) in pairs.items():
        a, b = [], []
        for _ in range(args.repeats):
            a.append(_per_call(slow, args.n))
            b.append(_per_call(fast, args.n))
        ma, mb = statistics.median(a), statistics.median(b)
        print(f'| {name} | {ma * 1e6:.1f} | {mb * 1e6:.1f} | {ma / mb:.1f} |')

    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    vessels = np.array([[v.id, v.x, v.y, v.speed * math.cos(v.heading),
                         v.speed * math.sin(v.heading), v.heading, v.speed, v.length, v.beam]
                        for v in sc.vessels])
    plan = np.cumsum(np.full((50, 2), 100.0), axis=0)
    track = np.cumsum(np.full((450, 2), 20.0), axis=0)
    common = dict(safety_distance=sc.ship_domain.usv_safety_distance, usv_size=(88.0, 13.0),
                  domain=sc.ship_domain)
    now = dict(stamp=stamp, usv_pose=(0.0, 0.0, 0.1), vessels=vessels, plan_xy=plan,
               track_xy=track)
    kept = Scene(islands=sc.static_obstacles, **common)
    n = max(1, args.n // 100)
    a, b = [], []
    for _ in range(args.repeats):
        a.append(_per_call(lambda: serialize_message(
            scene_markers(islands=sc.static_obstacles, **common, **now)), n))
        b.append(_per_call(lambda: serialize_message(kept.markers(**now)), n))
    ma, mb = statistics.median(a), statistics.median(b)
    print(f'\n| /scene/markers (workspace 1: 9 islands, 4 vessels, a 50-point plan, a 450-point '
          f'track), built and serialised | from scratch {ma * 1e3:.2f} ms | kept Scene '
          f'{mb * 1e3:.2f} ms | {ma / mb:.1f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
