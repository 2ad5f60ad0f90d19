#!/usr/bin/env python3
"""Regenerate the recorded encounters in ``test/data/`` (head-on, crossing, overtaking).

For each ``test/data/<encounter>.yaml`` this runs, on a private ROS domain (localhost only):

* the simulator (``python -m usv_sim.node``, the clock source) on that scenario,
* the planner (``python -m usv_planner.node``, ``use_sim_time``) recording every topic it
  publishes and subscribes to ``test/data/<encounter>/`` (MCAP rosbag2, with its parameters
  and the scenario text in the bag's ``custom_data``),
* and, in this process, a ``/goal_pose`` publisher that sends the scenario's goal stamped
  with the current sim time once the planner is subscribed.

The run ends when the simulator exits (goal reached or ``--time-limit``); the planner is
then stopped with SIGINT so its bag is complete. ``test/test_replay.py`` replays each bag
into a fresh planner and expects the same plans. Each bag stores the recording planner's
output fingerprint (``usv_planner.fingerprint``: its plans for fixed inputs and seeds); when
the planner plans differently the replay tests fail and name this script: re-record then.

    /tmp/venv/bin/python scripts/make_test_bags.py            # all three
    /tmp/venv/bin/python scripts/make_test_bags.py headon     # one
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from usv_interfaces_py.process import ros_args

ROOT = Path(__file__).resolve().parent.parent

DATA = ROOT / 'test' / 'data'
ENCOUNTERS = ('headon', 'crossing', 'overtaking')

#: Planner parameters of the recorded runs (stored in each bag; the replay reuses them).
#: (replace_margin 0: every better plan is published, so the bags hold many plans to compare)
PLANNER_PARAMS = {'algorithm': 'acols_oc', 'iterations': 30, 'replan_period': 5.0, 'seed': 7,
                  'replace_margin': 0.0}
SIM_PARAMS = {'real_time_factor': 10.0, 'dt': 0.1, 'publish_rate': 5.0, 'wait_for_plan': 10.0}


def ros_env(domain_id: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               RMW_IMPLEMENTATION='rmw_fastrtps_cpp', PYTHONUNBUFFERED='1')
    return env


def publish_goal(goal: tuple[float, float], start_sim, *, timeout_s: float = 30.0) -> None:
    """Once the planner listens on /goal_pose, call ``start_sim()``; publish ``goal`` stamped
    with the first sim time after 0.2 s."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    from usv_interfaces_py.convert import goal_to_pose_stamped
    from usv_interfaces_py.topics import CLOCK, GOAL, qos_for

    context = Context()
    rclpy.init(context=context, args=[])
    try:
        node = rclpy.create_node('make_test_bags_goal', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        latest: list = []
        node.create_subscription(Clock, CLOCK, lambda m: latest.append(m.clock), qos_for(CLOCK))
        pub = node.create_publisher(PoseStamped, GOAL, qos_for(GOAL))
        deadline = time.monotonic() + timeout_s
        while pub.get_subscription_count() == 0:
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise RuntimeError(f'no planner subscribed to /goal_pose within {timeout_s} s')
        start_sim()
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
            if latest and latest[-1].sec + latest[-1].nanosec * 1e-9 > 0.2:
                pub.publish(goal_to_pose_stamped(goal[0], goal[1], latest[-1]))
                for _ in range(10):
                    executor.spin_once(timeout_sec=0.02)
                return
        raise RuntimeError(f'no /clock within {timeout_s} s')
    finally:
        rclpy.try_shutdown(context=context)


def make_bag(encounter: str, *, domain_id: int, time_limit: float) -> Path:
    from usv_interfaces_py.scenario import load_scenario

    scenario_path = DATA / f'{encounter}.yaml'
    scenario = load_scenario(scenario_path)
    out = DATA / encounter
    if out.exists():
        shutil.rmtree(out)
    env = ros_env(domain_id)
    rel = str(scenario_path.relative_to(ROOT))
    planner = subprocess.Popen(
        [sys.executable, '-m', 'usv_planner.node',
         *ros_args({'use_sim_time': True, 'scenario': rel, 'record': str(out.relative_to(ROOT)),
                    **PLANNER_PARAMS})], cwd=ROOT, env=env)
    sims: list[subprocess.Popen] = []

    def start_sim() -> None:
        time.sleep(1.0)  # the planner's other subscriptions
        sims.append(subprocess.Popen(
            [sys.executable, '-m', 'usv_sim.node',
             *ros_args({'scenario': rel, 'time_limit': time_limit, 'exit_on_finish': True,
                        **SIM_PARAMS})], cwd=ROOT, env=env, stdout=subprocess.DEVNULL))

    sim = None
    try:
        publish_goal(scenario.goal, start_sim)
        sim = sims[0]
        sim.wait(timeout=time_limit / SIM_PARAMS['real_time_factor'] + 120)
        time.sleep(0.5)
    finally:
        for sim in sims:
            if sim.poll() is None:
                sim.send_signal(signal.SIGINT)
                sim.wait(timeout=20)
        planner.send_signal(signal.SIGINT)
        planner.wait(timeout=20)
    size = sum(f.stat().st_size for f in out.iterdir())
    print(f'{encounter}: {out.relative_to(ROOT)} {size / 1024:.0f} KiB '
          f'(planner exit {planner.returncode})')
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('encounters', nargs='*', metavar='ENCOUNTER',
                        help=f'any of {", ".join(ENCOUNTERS)} (default: all)')
    parser.add_argument('--time-limit', type=float, default=120.0, help='sim time per run [s]')
    args = parser.parse_args(argv)
    for enc in args.encounters:
        if enc not in ENCOUNTERS:
            parser.error(f'unknown encounter {enc!r}; choose from {", ".join(ENCOUNTERS)}')
    args.encounters = args.encounters or list(ENCOUNTERS)
    from domain_coordinator import domain_id

    with domain_id() as did:
        os.environ.update(ros_env(did))
        for enc in args.encounters:
            make_bag(enc, domain_id=did, time_limit=args.time_limit)
    return 0


if __name__ == '__main__':
    sys.exit(main())
