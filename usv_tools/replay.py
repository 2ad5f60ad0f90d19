"""``usv_replay``: replay a recorded encounter into a planner and compare its plans.

    usv_replay test/data/headon                    # same parameters/seed: plans must match
    usv_replay BAG --rate 5 --algorithm aco --tolerance 0.10
    usv_replay BAG --planner-args -p iterations:=100

The bag must have been recorded by ``planner_node`` (``record:=DIR``): it holds the inputs
the planner received (``/clock``, ``/usv/odom``, ``/obstacles/*``, ``/goal_pose``), the
``/plan`` messages it published, and, in its ``custom_data``, the planner's parameters and
the scenario text. :func:`replay_bag` starts a fresh planner with those parameters (plus
``--algorithm``/``--planner-args`` overrides), plays the inputs into it at the recorded
timing (or ``rate`` times faster), collects its ``/plan`` messages and pairs them with the
recorded ones by plan start time (the header stamp).

A pair *matches* when the poses are identical (same inputs and seed: the expected case),
or else when the objectives, both recomputed the same way -- the path scored on the
replanner's problem for that replan's inputs, rebuilt from the bag with the planner's own
:class:`~usv_planner.schedule.ReplanSchedule` -- differ by at most ``tolerance``
(relative). Exit code 0: every recorded plan has a matching replayed plan; 1: not; 2: bad
input (no bag, no recorded plans, bad arguments, the planner failed to start).

Determinism limits: exact reproduction needs the same parameters and seed, a
``time_budget`` of 0, ``drop_late_replans`` false, and the same numba/numpy build; a goal or
static map arriving within one message of a replan time may race with it (see
``usv_planner.node``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

# only what the arguments need is imported here (the algorithms' names): --help, --version
# and a bad argument answer without loading numpy, rclpy or the JIT kernels; each function
# below imports what it uses
from usv_interfaces_py.params import ConfigError
from usv_interfaces_py.topics import GOAL, ODOM, PLAN, STATIC, TRACKS
from usv_planner.algorithms import ALGORITHMS

from .cli import Parser, existing_dir, number, writable_file

if TYPE_CHECKING:
    import numpy as np

    from usv_planner.replanner import Replanner

__all__ = ['PlanComparison', 'ReplayReport', 'main', 'planner_fingerprint', 'recorded_replans',
           'replay_bag']


@dataclass(frozen=True)
class PlanComparison:
    """One recorded plan and its replayed counterpart (``replayed_*`` NaN when missing)."""

    start_s: float
    poses: int
    replayed_poses: int
    identical: bool
    recorded_objective: float
    replayed_objective: float
    match: bool
    note: str = ''

    @property
    def rel_diff(self) -> float:
        if not (math.isfinite(self.recorded_objective) and
                math.isfinite(self.replayed_objective)):
            return math.nan
        return abs(self.replayed_objective - self.recorded_objective) / max(
            abs(self.recorded_objective), 1e-12)


@dataclass
class ReplayReport:
    """Result of :func:`replay_bag`; ``ok`` is True when every recorded plan matched."""

    bag: str
    rate: float
    tolerance: float
    comparisons: list[PlanComparison] = field(default_factory=list)
    extra_plans: int = 0  # replayed plans with no recorded counterpart
    published: dict[str, int] = field(default_factory=dict)
    planner_returncode: int | None = None
    #: the planner's output fingerprint (usv_planner.fingerprint) when the bag was recorded
    #: and now (None: not in the bag / the bag's parameters are not this version's)
    recorded_fingerprint: str | None = None
    fingerprint: str | None = None

    @property
    def same_planner(self) -> bool:
        """The replayed planner plans as the recording one did on the fingerprint's fixed
        inputs; False: identical plans are not expected (re-record the bag; for test/data:
        scripts/make_test_bags.py)."""
        return self.fingerprint is not None and self.fingerprint == self.recorded_fingerprint

    @property
    def ok(self) -> bool:
        return bool(self.comparisons) and all(c.match for c in self.comparisons)

    @property
    def identical(self) -> int:
        return sum(c.identical for c in self.comparisons)

    def summary(self) -> str:
        lines = [f'{self.bag}: {len(self.comparisons)} recorded plans, {self.identical} identical, '
                 f'{sum(c.match for c in self.comparisons)} matching (tolerance '
                 f'{self.tolerance:g}), {self.extra_plans} extra replayed -> '
                 f'{"MATCH" if self.ok else "MISMATCH"}']
        if not self.same_planner:
            lines.append(f'  note: the planner plans differently from the one that recorded '
                         f'this bag (output fingerprint {self.fingerprint} vs recorded '
                         f'{self.recorded_fingerprint}); identical plans are not expected')
        for c in self.comparisons:
            if not c.identical:
                lines.append(f'  t={c.start_s:8.2f} s  recorded {c.recorded_objective:.6g}  '
                             f'replayed {c.replayed_objective:.6g}  '
                             f'{"ok" if c.match else "MISMATCH"} {c.note}')
        return '\n'.join(lines)


class ReplayError(ValueError):
    """Bad input to the replay (exit code 2)."""


def _planner_config(bag_dir: Path) -> tuple[dict, str | None]:
    from usv_interfaces_py.replay import bag_custom_data

    custom = bag_custom_data(bag_dir)
    config = json.loads(custom['usv_planner.config']) if 'usv_planner.config' in custom else {}
    return config, custom.get('usv_planner.scenario_yaml')


def _scenario_file(config: dict, scenario_yaml: str | None, tmpdir: Path) -> str:
    """The recorded scenario: its path if it still exists, else the text stored in the bag."""
    from usv_planner.config import resolve_scenario_path

    path = config.get('scenario')
    if path:
        resolved = resolve_scenario_path(path)
        if Path(resolved).exists():
            if scenario_yaml is None or Path(resolved).read_text() == scenario_yaml:
                return resolved
    if scenario_yaml is None:
        raise ReplayError('the bag stores no scenario; pass --planner-args -p scenario:=FILE')
    out = tmpdir / 'scenario.yaml'
    out.write_text(scenario_yaml)
    return str(out)


def _param_args(params: dict) -> list[str]:
    out = []
    for key, value in params.items():
        if key == 'record' or value is None:
            continue
        if isinstance(value, bool):
            text = 'true' if value else 'false'
        elif isinstance(value, float) and math.isnan(value):
            text = '.nan'
        else:
            text = str(value)
            if text == '':
                continue
        out += ['-p', f'{key}:={text}']
    return out


def recorded_replans(bag_dir: str | Path, config: dict, base=None) -> dict[float, dict]:
    """Each replan's inputs, rebuilt from the bag's input messages (plan start -> inputs),
    refusing what the planner node refuses (:func:`usv_planner.node.feed`); goals are checked
    against ``base``'s bounds when given."""
    from usv_interfaces_py.bag import read_messages
    from usv_planner.config import PlannerConfig
    from usv_planner.node import feed
    from usv_planner.schedule import ReplanSchedule

    goal = None
    if config.get('goal_x') is not None and math.isfinite(config['goal_x']) and \
            math.isfinite(config.get('goal_y', math.nan)):
        goal = (config['goal_x'], config['goal_y'])
    sched = ReplanSchedule(config.get('replan_period', 2.0),
                           input_timeout_s=config.get('input_timeout', 1.0), goal=goal,
                           max_stamp_jump_s=config.get('max_stamp_jump', 60.0),
                           bounds=None if base is None else base.bounds)
    if base is not None:  # the node's schedule: its chart, goal and jump rules
        try:
            known = {f: config[f] for f in PlannerConfig.__dataclass_fields__ if f in config}
            known['record'] = ''  # (the bag itself)
            sched = PlannerConfig.from_values(known).schedule(base)
        except ConfigError:
            pass
    jobs: dict[float, dict] = {}
    # each message judged against the clock the node had when it arrived (its receive time)
    for topic, _, t_ns, msg in read_messages(bag_dir, (ODOM, TRACKS, STATIC, GOAL)):
        feed(sched, topic, msg, t_ns * 1e-9)
        while (job := sched.next_job()) is not None:
            jobs[round(job[1]['now_s'], 6)] = job[1]
    return jobs


def _on_grid(replanner, rows: np.ndarray) -> bool:
    """True when every row inside the bounds lies on a grid node (a grid path, not the
    flyable path with its fillets, which has no objective of its own)."""
    import numpy as np

    b, res = replanner.base.bounds, replanner.base.grid_resolution
    x, y = rows[:, 1], rows[:, 2]
    inside = (x >= b[0]) & (x <= b[1]) & (y >= b[2]) & (y <= b[3])
    f = np.concatenate([(x[inside] - b[0]) / res, (y[inside] - b[2]) / res])
    return bool(np.all(np.abs(f - np.round(f)) < 1e-6))


def planner_fingerprint(params: dict) -> str | None:
    """The output fingerprint (:mod:`usv_planner.fingerprint`) of the planner the recorded
    parameters ``params`` describe (``scenario`` a path), with this version's code; None
    when they are not this version's parameters."""
    from usv_planner.config import PlannerConfig
    from usv_planner.fingerprint import config_fingerprint

    try:
        return config_fingerprint(PlannerConfig.from_values({**params, 'record': ''}))
    except (ConfigError, TypeError):
        return None


def _scorer(params: dict, base) -> Replanner:
    """A Replanner that scores plans on the problem the recorded planner planned on (its
    margins included); the scenario's plain problem for a bag whose config is not this
    version's."""
    from usv_planner.config import PlannerConfig
    from usv_planner.replanner import Replanner

    try:
        cfg = PlannerConfig.from_values({**params, 'record': '', 'iterations': 1})
        return cfg.flight_planner(base).replanner
    except ConfigError:
        return Replanner(base, algorithm=params.get('algorithm', 'acols_oc'),
                         iterations_per_replan=1,
                         use_scenario_obstacles=params.get('use_scenario_obstacles', True))


def _score(replanner, inputs: dict | None, rows: np.ndarray) -> float:
    """The objective of a recorded or replayed grid plan on its inputs; NaN for a flyable
    (smoothed) plan, which is then compared only as identical or not."""
    from usv_planner.replanner import ReplannerError

    if inputs is None or inputs['goal'] is None or len(rows) < 2 or not _on_grid(replanner, rows):
        return math.nan
    try:
        problem = replanner.problem_for(inputs['state'], inputs['tracks'], inputs['static'],
                                        inputs['goal'], now_s=inputs['now_s'],
                                        tracks_stamp_s=inputs['tracks_stamp_s'])
    except ReplannerError:
        return math.nan
    return replanner.score(problem, rows)


def compare_plans(recorded: list, replayed: list, *, replanner, jobs: dict[float, dict],
                  tolerance: float) -> tuple[list[PlanComparison], int]:
    """Pair plans (``nav_msgs/Path``) by header stamp and compare them."""
    import numpy as np

    from usv_interfaces_py.convert import path_to_array, stamp_to_sec

    def by_stamp(msgs):
        out = {}
        for m in msgs:
            out[round(stamp_to_sec(m.header.stamp), 6)] = path_to_array(m)
        return out

    rec, rep = by_stamp(recorded), by_stamp(replayed)
    comparisons = []
    for t in sorted(rec):
        a = rec[t]
        b = rep.get(t)
        inputs = jobs.get(t)
        if b is None:
            comparisons.append(PlanComparison(t, len(a), 0, False, _score(replanner, inputs, a),
                                              math.nan, False, 'no replayed plan'))
            continue
        identical = a.shape == b.shape and bool(np.allclose(a[:, :4], b[:, :4], rtol=0,
                                                            atol=1e-6))
        if identical:
            comparisons.append(PlanComparison(t, len(a), len(b), True, math.nan, math.nan, True))
            continue
        oa, ob = _score(replanner, inputs, a), _score(replanner, inputs, b)
        ok = math.isfinite(oa) and math.isfinite(ob) and \
            abs(ob - oa) <= tolerance * max(abs(oa), 1e-12)
        note = '' if inputs is not None else '(inputs not found in the bag)'
        comparisons.append(PlanComparison(t, len(a), len(b), False, oa, ob, bool(ok), note))
    return comparisons, len(set(rep) - set(rec))


def replay_bag(bag_dir: str | Path, *, rate: float = 1.0, algorithm: str | None = None,
               tolerance: float = 0.05, planner_args: list[str] | tuple[str, ...] = (),
               spawn_planner: bool = True, context=None, env: dict[str, str] | None = None,
               settle_timeout_s: float = 30.0, log=None) -> ReplayReport:
    """Replay ``bag_dir`` into a planner and compare its plans with the recorded ones.

    Args:
        rate: playback speed (1 = recorded timing).
        algorithm: run the replay with this optimizer instead of the recorded one.
        tolerance: relative objective difference accepted for non-identical plans.
        planner_args: extra ``--ros-args`` items for the spawned planner
            (e.g. ``['-p', 'iterations:=100']``).
        spawn_planner: start ``python -m usv_planner.node`` with the recorded parameters
            (False: a planner is already running on the graph, started fresh by the caller).
        context: an initialised rclpy Context (default: a private one).
        env: environment of the spawned planner (default: ``os.environ``).
    Raises:
        ReplayError: bad input (exit code 2 in the CLI).
    """
    import rclpy
    from rclpy.context import Context

    from usv_interfaces_py.bag import read_messages
    from usv_interfaces_py.convert import stamp_to_sec
    from usv_interfaces_py.errors import BagError
    from usv_interfaces_py.replay import bag_custom_data, play_bag
    from usv_interfaces_py.scenario import ScenarioError, load_scenario

    bag = Path(bag_dir)
    if not (bag / 'metadata.yaml').exists():
        raise ReplayError(f'{bag} is not a complete rosbag2 bag (no metadata.yaml)')
    if not rate >= 0:
        raise ReplayError(f'rate = {rate!r}: must be >= 0')
    config, scenario_yaml = _planner_config(bag)
    recorded_fp = bag_custom_data(bag).get('usv_planner.output_fingerprint')
    try:
        recorded = [m for _, _, _, m in read_messages(bag, (PLAN,))]
    except BagError as exc:
        raise ReplayError(str(exc)) from None
    if not recorded:
        raise ReplayError(f'{bag} has no recorded /plan messages to compare with')
    log = log or (lambda text: None)

    with tempfile.TemporaryDirectory(prefix='usv_replay_') as tmp:
        params = dict(config)
        params['scenario'] = _scenario_file(config, scenario_yaml, Path(tmp))
        if algorithm is not None:
            params['algorithm'] = algorithm
        try:
            base = load_scenario(params['scenario'])
        except ScenarioError as exc:
            raise ReplayError(str(exc)) from None
        scorer = _scorer(params, base)
        jobs = recorded_replans(bag, config, base)

        proc = None
        if spawn_planner:
            cmd = [sys.executable, '-m', 'usv_planner.node', '--ros-args',
                   '-p', 'use_sim_time:=true', *_param_args(params), *planner_args]
            log('planner: ' + ' '.join(cmd))
            proc = subprocess.Popen(cmd, env=env or dict(os.environ), stderr=subprocess.PIPE,
                                    text=True)
        own_context = context is None
        if own_context:
            context = Context()
            rclpy.init(context=context, args=[])
        n_expected = len({round(stamp_to_sec(m.header.stamp), 6) for m in recorded})
        report = ReplayReport(bag=str(bag), rate=rate, tolerance=tolerance,
                              recorded_fingerprint=recorded_fp,
                              fingerprint=planner_fingerprint(params))
        try:
            if proc is not None:
                time.sleep(0.5)
                if proc.poll() is not None:
                    raise ReplayError(f'the planner exited with {proc.returncode}: '
                                      f'{proc.stderr.read().strip()}')
            try:
                playback = play_bag(
                    bag, context=context, rate=rate, collect=(PLAN,),
                    settle=lambda c: len({stamp_to_sec(m.header.stamp) for _, m in c[PLAN]})
                    >= n_expected, settle_timeout_s=settle_timeout_s)
            except BagError as exc:
                raise ReplayError(str(exc)) from None
            report.published = playback.published
            replayed = [m for _, m in playback.collected[PLAN]]
        finally:
            if own_context:
                rclpy.try_shutdown(context=context)
            if proc is not None:
                if proc.poll() is None:
                    proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
                report.planner_returncode = proc.returncode
        report.comparisons, report.extra_plans = compare_plans(
            recorded, replayed, replanner=scorer, jobs=jobs, tolerance=tolerance)
    return report


def main(argv: list[str] | None = None) -> int:
    """Console script ``usv_replay``."""
    parser = Parser(
        prog='usv_replay', description='Replay a recorded encounter into a fresh planner_node '
        'and compare its /plan with the recorded one.',
        epilog='Exit code 0: the plans match; 1: they do not; 2: a bad argument or bag\n'
        '(one line naming it).')
    parser.add_argument('bag', type=existing_dir,
                        help='bag directory recorded by planner_node (record:=DIR)')
    parser.add_argument('--rate', type=number(0.0, 1000.0), default=1.0, metavar='X',
                        help='playback speed [x recorded timing], in [0, 1000]; 0 = no pacing, '
                        'as fast as the planner takes it (default %(default)s)')
    parser.add_argument('--algorithm', choices=ALGORITHMS,
                        help='replay with this optimizer instead of the recorded one (default: '
                        'the recorded one)')
    parser.add_argument('--tolerance', type=number(0.0, None), default=0.05, metavar='REL',
                        help='relative objective difference accepted for plans that are not '
                        'identical, >= 0 (default %(default)s)')
    parser.add_argument('--planner-args', nargs=argparse.REMAINDER, default=[],
                        help='everything after this goes to the planner\'s --ros-args '
                        '(e.g. -p iterations:=100; default none)')
    parser.add_argument('--json', metavar='FILE', type=writable_file,
                        help='also write the comparison as JSON to FILE (default: not written)')
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a bad argument (2, one line)
        return int(exc.code or 0)
    try:
        report = replay_bag(args.bag, rate=args.rate, algorithm=args.algorithm,
                            tolerance=args.tolerance, planner_args=args.planner_args)
    except ReplayError as exc:
        print(f'usv_replay: {exc}', file=sys.stderr)
        return 2
    print(report.summary())
    if args.json:
        Path(args.json).write_text(json.dumps({
            'bag': report.bag, 'ok': report.ok, 'extra_plans': report.extra_plans,
            'same_planner': report.same_planner, 'fingerprint': report.fingerprint,
            'recorded_fingerprint': report.recorded_fingerprint,
            'plans': [{**c.__dict__, 'rel_diff': c.rel_diff} for c in report.comparisons]},
            indent=2, default=float))
    return 0 if report.ok else 1


if __name__ == '__main__':
    sys.exit(main())
