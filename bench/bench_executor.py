"""What one message costs the live bridge's executor: the CPU time of a raw rclpy
subscription (``usv_tools.live``'s kind) per message, under rclpy's SingleThreadedExecutor
and its EventsExecutor (``rclpy.experimental``), side by side in one run.

    .venv/bin/python bench/bench_executor.py [--messages 20000] [--repeats 3]

For each executor and repeat, a child process publishes ``--messages`` nav_msgs/Odometry
(reliable, depth 5000) in bursts of 1,000 every 0.5 s (about what the simulator sends at 100x
real time on each 10 Hz topic) and this process receives them raw on a thread spinning the
executor, as the bridge does, copying each message's bytes. Prints the CPU time of this
process per message received (median over repeats, the order alternating) and the ratio.
Runs on a ROS domain of its own (``ROS_DOMAIN_ID``, default 77), discovery on localhost.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import threading
import time

TOPIC = '/bench_executor'
BURST = 1000
BURST_PAUSE_S = 0.5


def _qos():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def publish(n: int) -> None:
    """The child: wait for the subscriber, publish ``n`` messages in bursts, linger."""
    import rclpy
    from nav_msgs.msg import Odometry

    rclpy.init()
    node = rclpy.create_node('bench_executor_publisher')
    pub = node.create_publisher(Odometry, TOPIC, _qos())
    while pub.get_subscription_count() < 1:
        time.sleep(0.05)
    time.sleep(0.5)
    msg = Odometry()
    for i in range(n):
        msg.header.stamp.sec = i
        pub.publish(msg)
        if i % BURST == BURST - 1:
            time.sleep(BURST_PAUSE_S)
    time.sleep(2.0)  # reliable delivery of the last burst before the writer goes


def receive(kind: str, n: int, env: dict) -> float:
    """CPU seconds of this process per message received under executor ``kind``."""
    import rclpy
    from nav_msgs.msg import Odometry

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(f'bench_executor_{kind}', context=ctx)
    count = [0]

    def callback(data) -> None:
        bytes(data)
        count[0] += 1

    node.create_subscription(Odometry, TOPIC, callback, _qos(), raw=True)
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor(context=ctx)
    else:
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    child = subprocess.Popen([sys.executable, __file__, '--publish', str(n)], env=env)
    cpu0, t0 = time.process_time(), time.monotonic()

    def spin() -> None:
        while count[0] < n and time.monotonic() - t0 < 300.0:
            executor.spin_once(timeout_sec=0.1)

    thread = threading.Thread(target=spin)
    thread.start()
    thread.join()
    cpu = time.process_time() - cpu0
    child.wait(timeout=60)
    executor.shutdown()
    node.destroy_node()
    ctx.try_shutdown()
    if count[0] < n:
        sys.exit(f'{kind}: received {count[0]} of {n} messages')
    return cpu / count[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--messages', type=int, default=20000, help='messages per run (default '
                    '%(default)s)')
    ap.add_argument('--repeats', type=int, default=3, help='runs per executor (default '
                    '%(default)s)')
    ap.add_argument('--publish', type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.publish is not None:
        publish(args.publish)
        return 0
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '77'),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    os.environ.update(env)
    per = {'single': [], 'events': []}
    for k in range(args.repeats):
        for kind in (('single', 'events') if k % 2 == 0 else ('events', 'single')):
            us = 1e6 * receive(kind, args.messages, env)
            per[kind].append(us)
            print(f'repeat {k}: {kind:6s} {us:6.0f} us of CPU per message', flush=True)
    single, events = (statistics.median(per[k]) for k in ('single', 'events'))
    print(f'\nmedian of {args.repeats}: SingleThreadedExecutor {single:.0f} us, '
          f'EventsExecutor {events:.0f} us per message; ratio {single / events:.1f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
