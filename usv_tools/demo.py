"""``usv_demo``: the closed loop, end to end — simulator and planner as real node processes.

    usv_demo --scenario config/workspace1.yaml --out DIR [--algorithm acols_oc]
             [--real-time-factor 0] [--time-limit 0] [--iterations 50] [--seed 0]
             [--no-lockstep] [--traffic passive|compliant|mixed] [--colregs on|off]
             [--foxglove [PORT]] [--foxglove-host HOST]

By default the simulator runs as fast as the loop goes (``--real-time-factor 0``, or
``inf``): in lockstep the outcome does not depend on the pace, so there is nothing to wait
for; ``--real-time-factor N`` (> 0) paces it at N sim seconds per wall second, to watch.

Starts ``simulator_node`` and ``planner_node`` (as ``python -m usv_sim.node`` and
``python -m usv_planner.node`` with ``--ros-args``), both recording MCAP bags under
``DIR/simulator`` and ``DIR/planner``; runs the encounter until the simulator reports the goal
reached or its time limit (in lockstep: the simulator's clock holds at each replan until the
planner has reported it, so a plan takes effect at the sim time it was planned for however
long it took, as in ``bench/bench_closed_loop.py``; ``--no-lockstep`` turns that off); then
stops the planner with SIGINT, prints a summary table and writes ``DIR/summary.json`` (the
simulator's summary plus ``replans``, ``replan_time_median_s``, ``replan_time_p95_s``,
``wall_time_s`` and ``planner_rss_max_MB``; ``safe`` is the simulator's hull-based judgement,
SPEC §7) and ``DIR/trajectory.png`` (collisions, groundings, margin intrusions and red-zone
entries marked where they happened). While it runs, a progress bar in sim time (from the simulator's
``/diagnostics``). Exit code 0 for a safe arrival (goal reached within one hull length, no
collision, grounding, margin intrusion or red-zone entry), 1 otherwise, 2 for bad arguments
(including a scenario whose grid the vessel cannot fly).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

# only what the arguments need is imported here (the parameter tables, the algorithms'
# names): --help, --version and a bad argument answer without loading numpy, rclpy, the JIT
# kernels or matplotlib; each function below imports what it uses
from usv_planner.algorithms import ALGORITHMS
from usv_planner.parameters import PARAMETERS as PLANNER_PARAMETERS
from usv_sim.node_config import PARAMETERS as SIMULATOR_PARAMETERS

from .cli import Parser, integer, number, port, writable_dir


def _stop(proc: subprocess.Popen, sig=signal.SIGINT, timeout: float = 20.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


#: the signals that stop a run: Ctrl-C, systemd/docker/CI timeouts, a closed terminal
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Stopped(Exception):
    """A stop signal arrived (:data:`STOP_SIGNALS`); ``signum`` says which."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class NodeGroup:
    """The run's node processes, stopped together and for certain.

    Each node runs in its own session (a terminal's Ctrl-C reaches ``usv_demo`` only, which
    passes one SIGINT on) and gets SIGTERM if ``usv_demo`` itself dies (``PR_SET_PDEATHSIG``).
    While :meth:`watch` runs, SIGINT, SIGTERM and SIGHUP raise :class:`Stopped`;
    :meth:`stop_all` then ignores repeats except to hurry: it sends each node SIGINT, a
    repeated signal (or ``grace_s``) escalates to SIGTERM (both close the bags), and only a
    node that outlives ``grace_s`` more is killed. The caller's domain reservation outlives
    every node because :meth:`stop_all` returns only when they are gone.
    """

    def __init__(self) -> None:
        self.procs: dict[str, subprocess.Popen] = {}
        self._hurry = False
        self._old: dict[int, object] = {}

    def start(self, name: str, cmd: list[str], **kwargs) -> subprocess.Popen:
        # no stop signal between the fork and the bookkeeping (the child unblocks them)
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            proc = subprocess.Popen(cmd, start_new_session=True, preexec_fn=_die_with_parent,
                                    **kwargs)
            self.procs[name] = proc
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        return proc

    def watch(self) -> None:
        """From now on a stop signal raises :class:`Stopped` in the main thread."""
        def raise_stopped(signum, _frame):
            raise Stopped(signum)
        for sig in STOP_SIGNALS:
            self._old[sig] = signal.signal(sig, raise_stopped)

    def stop_all(self, grace_s: float = 20.0) -> dict[str, int | None]:
        """Stop every node (SIGINT, then SIGTERM, then SIGKILL); returns their exit codes."""
        def hurry(_signum, _frame):
            self._hurry = True
        for sig in STOP_SIGNALS:
            signal.signal(sig, hurry)
        try:
            live = [p for p in self.procs.values() if p.poll() is None]
            for p in live:
                p.send_signal(signal.SIGINT)
            for sig, wait_s in ((signal.SIGTERM, grace_s), (signal.SIGKILL, grace_s)):
                deadline = time.monotonic() + wait_s
                while any(p.poll() is None for p in live) and time.monotonic() < deadline \
                        and not self._hurry:
                    time.sleep(0.05)
                self._hurry = False
                for p in live:
                    if p.poll() is None:
                        p.send_signal(sig)
            for p in live:
                p.wait()
        finally:
            for sig in STOP_SIGNALS:
                signal.signal(sig, self._old.get(sig, signal.SIG_DFL))
        return {name: p.returncode for name, p in self.procs.items()}


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """SIGTERM this process when its parent dies (Linux ``PR_SET_PDEATHSIG``; else nothing);
    the stop signals unblocked (:meth:`NodeGroup.start` blocks them around the fork)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    try:
        import ctypes
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def rss_mb(pid: int) -> float:
    """Resident memory [MB] of a process (Linux /proc), 0 when unknown."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError):
        pass
    return 0.0


class Progress:
    """A progress bar in sim time, from the simulator's ``/diagnostics`` (``sim_time_s`` and
    ``goal_distance_m``), listened to by a small rclpy node of its own (own context).
    On a terminal one line redrawn in place; otherwise a line per 10 % of the time limit."""

    WIDTH = 30

    def __init__(self, time_limit_s: float, env: dict) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.limit = float(time_limit_s)
        self.sim_t = 0.0
        self.goal_m = math.nan
        self.tty = sys.stderr.isatty()
        self._printed = -1
        self._ctx = None
        try:
            os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE',
                                  env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'))
            if env.get('ROS_DOMAIN_ID'):
                os.environ.setdefault('ROS_DOMAIN_ID', env['ROS_DOMAIN_ID'])
            self._ctx = rclpy.Context()
            # usv_demo's own handlers stop the run (NodeGroup); rclpy's must not shut this
            # context down under the spinning thread
            rclpy.init(context=self._ctx, signal_handler_options=SignalHandlerOptions.NO)
            self._node = rclpy.create_node('usv_demo_progress', context=self._ctx)
            self._node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
            self._exec = SingleThreadedExecutor(context=self._ctx)
            self._exec.add_node(self._node)
            self._thread = threading.Thread(target=self._spin, daemon=True)
            self._thread.start()
        except Exception as exc:  # progress is a nicety, never fatal
            print(f'usv_demo: no progress bar ({exc})', file=sys.stderr)
            self._ctx = None

    def _spin(self) -> None:
        try:
            while self._ctx is not None and self._ctx.ok():
                self._exec.spin_once(timeout_sec=0.1)
        except Exception:  # shut down under us
            pass

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            kv = {v.key: v.value for v in status.values}
            if 'sim_time_s' in kv and 'goal_distance_m' in kv:
                self.sim_t = float(kv['sim_time_s'])
                self.goal_m = float(kv['goal_distance_m'])

    def show(self, wall_s: float) -> None:
        frac = min(1.0, self.sim_t / self.limit) if self.limit > 0 else 0.0
        if self.tty:
            n = int(round(frac * self.WIDTH))
            goal = f'{self.goal_m / 1000:.2f} km to the goal' if math.isfinite(self.goal_m) \
                else 'waiting for the first plan'
            print(f'\r  [{"#" * n}{"." * (self.WIDTH - n)}] {self.sim_t:6.0f} / '
                  f'{self.limit:.0f} s sim, {goal}, {wall_s:.0f} s wall   ', end='',
                  file=sys.stderr, flush=True)
        elif int(frac * 10) > self._printed:
            self._printed = int(frac * 10)
            print(f'usv_demo: {self.sim_t:.0f} / {self.limit:.0f} s sim '
                  f'({self.goal_m:.0f} m to the goal), {wall_s:.0f} s wall', file=sys.stderr,
                  flush=True)

    def close(self, wall_s: float) -> None:
        self.show(wall_s)
        if self.tty:
            print(file=sys.stderr)
        if self._ctx is not None:
            ctx, self._ctx = self._ctx, None
            self._thread.join(timeout=5.0)  # it sees _ctx None within one spin_once
            try:
                self._node.destroy_node()
                ctx.try_shutdown()
            except Exception:
                pass


def replan_stats(planner_bag: Path) -> dict:
    """Replans and their runtimes, from the planner's recorded /diagnostics."""
    import numpy as np

    from usv_interfaces_py.bag import read_messages
    from usv_interfaces_py.lockstep import REPLAN_INDEX

    runtimes = []
    seen = set()
    for _, _, _, msg in read_messages(planner_bag, topics=['/diagnostics']):
        for status in msg.status:
            kv = {v.key: v.value for v in status.values}
            if 'runtime_s' in kv and REPLAN_INDEX in kv and kv[REPLAN_INDEX] not in seen:
                seen.add(kv[REPLAN_INDEX])
                runtimes.append(float(kv['runtime_s']))
    arr = np.array(runtimes)
    return {'replans': len(runtimes),
            'replan_time_median_s': float(np.median(arr)) if len(arr) else None,
            'replan_time_p95_s': float(np.percentile(arr, 95)) if len(arr) else None}


def plan_delays(sim_bag: Path) -> dict:
    """How late the plans took effect: for every /plan the simulator received, its receipt
    time in the simulator's bag (sim time) minus the plan's header stamp (the sim time it was
    planned from) [s of sim time]. In lockstep about one publish period; without it the
    replan's wall time x the real-time factor."""
    import numpy as np

    from usv_interfaces_py.bag import read_messages
    from usv_interfaces_py.convert import ns_to_sec, stamp_to_sec

    delays = [ns_to_sec(t_ns) - stamp_to_sec(msg.header.stamp)
              for _, _, t_ns, msg in read_messages(sim_bag, topics=['/plan'])]
    arr = np.array(delays)
    return {'plan_delay_median_s': float(np.median(arr)) if len(arr) else None,
            'plan_delay_max_s': float(np.max(arr)) if len(arr) else None}


def read_run(sim_bag: Path, planner_bag: Path):
    """Flown trajectory (t, x, y, yaw), vessel tracks {id: (t, x, y, vx, vy)} and plans."""
    import numpy as np

    from rclpy.serialization import deserialize_message

    from usv_interfaces_py import cdr
    from usv_interfaces_py.bag import message_class, read_messages, read_raw
    from usv_interfaces_py.convert import cloud_to_tracks, odom_to_array, path_to_array, \
        stamp_to_sec
    from usv_interfaces_py.tracks import Track

    flown, tracks = [], {}
    # the simulator's own bytes: read straight (cdr.py), 20 times faster than through rclpy
    # messages (68,000 of them on workspace 1); any other layout through rclpy and convert
    for topic, msg_type, _, data in read_raw(sim_bag, topics=['/usv/odom',
                                                              '/obstacles/tracks']):
        odom = topic == '/usv/odom'
        read = cdr.decode_odom(data) if odom else cdr.decode_tracks(data)
        if read is not None:
            t, _frame, value = read
        else:
            msg = deserialize_message(data, message_class(msg_type))
            t = stamp_to_sec(msg.header.stamp)
            value = odom_to_array(msg) if odom else cloud_to_tracks(msg)
        if odom:
            flown.append((t, value[0], value[1], value[2]))
        else:
            for row in value:
                tracks.setdefault(int(row[Track.ID]), []).append((t, *row[:Track.ID]))
    plans = [path_to_array(msg) for _, _, _, msg in read_messages(planner_bag, topics=['/plan'])]
    return (np.array(flown).reshape(-1, 4), {k: np.array(v) for k, v in tracks.items()},
            [p for p in plans if len(p)])


#: how each kind of event is marked on the trajectory (SPEC §7's judging)
EVENT_STYLE = {'collision': ('X', '#d62728', 'collision'),
               'grounding': ('s', '#8c564b', 'grounding'),
               'margin': ('^', '#ff7f0e', 'margin intrusion'),
               'red_zone': ('o', '#e377c2', 'red-zone entry')}


def _role_text(e: dict) -> str:
    """A vessel's COLREG encounter as the legend says it ('crossing give-way: port_first')."""
    text = e['kind'].replace('_', ' ')
    if not e.get('risk', True):
        text += ', no risk'
    if e.get('violations'):
        text += ': ' + ', '.join(e['violations'])
    return text


def trajectory_figure(scenario, flown, tracks, plans, events=(), colregs=()):
    """The figure of :func:`plot_trajectory` (a matplotlib Figure, not saved)."""
    import numpy as np
    from matplotlib import patheffects
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from usv_interfaces_py.domain import domain_axes

    from .figures import (ZONE_STYLE, _plt, domain_polygon, draw_workspace, label_inside,
                          place_labels)

    roles = {}
    for e in colregs:
        roles.setdefault(int(e['vessel']), e)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 8.5))
    x_min, x_max, y_min, y_max = scenario.bounds
    horizon = float(flown[-1, 0]) if len(flown) else 200.0
    draw_workspace(ax, scenario.without_vessels(), horizon)
    # the plans under the flown track, thin and light: many replans overlap, and the track
    # (with a white casing) stays visible over them
    for i, p in enumerate(plans):
        ax.plot(p[:, 1], p[:, 2], color='#1f77b4', lw=0.5, alpha=0.18, zorder=4, gid='plan',
                label=f'plans ({len(plans)} published)' if i == 0 else None)
    if len(flown):
        ax.plot(flown[:, 1], flown[:, 2], color='k', lw=2.0, label='flown (CyberShip II)',
                zorder=6, path_effects=[patheffects.withStroke(linewidth=4.0,
                                                               foreground='white')])
    ax.set_xlim(x_min, x_max)
    ax.set_ylim(y_min, y_max)
    ax.set_aspect('equal')
    dom = scenario.ship_domain
    handles = []
    for vid, tr in sorted(tracks.items()):
        e = roles.get(int(vid))
        hard = e is not None and bool(e.get('violations'))
        ax.plot(tr[:, 1], tr[:, 2], color='#444444', ls=':', lw=1.0, zorder=3)
        label_inside(ax, tr[0, 1], tr[0, 2], f'V{vid}', fontsize=8, color='#444444')
        handles.append(Line2D([], [], color='#d62728' if hard else '#444444', ls=':', lw=1.0,
                              label=f'V{vid}: ' + (_role_text(e) if e is not None
                                                   else 'no encounter judged')))
        if not len(flown):
            continue
        ux = np.interp(tr[:, 0], flown[:, 0], flown[:, 1])
        uy = np.interp(tr[:, 0], flown[:, 0], flown[:, 2])
        k = int(np.argmin(np.hypot(ux - tr[:, 1], uy - tr[:, 2])))
        t, x, y, vx, vy, length, beam = tr[k]
        speed, heading = math.hypot(vx, vy), math.atan2(vy, vx)
        axes = domain_axes(speed, length, beam, dom)
        for (name, color), scale in zip(ZONE_STYLE, (dom.green_scale, dom.blue_scale, 1.0)):
            px, py = domain_polygon(x, y, heading, axes, scale)
            ax.fill(px, py, color=color, alpha=0.10 if name != 'red' else 0.25, lw=0)
            ax.plot(px, py, color=color, lw=0.7)
        ax.plot([ux[k], x], [uy[k], y], 'k-', lw=0.5)
        label_inside(ax, x, y, f'V{vid} t={t:.0f} s', fontsize=7,
                     color='#d62728' if hard else 'k')
    seen = set()
    for ev in events:
        marker, color, label = EVENT_STYLE.get(ev.get('kind'), ('*', 'k', ev.get('kind')))
        ax.plot(ev['x'], ev['y'], marker, color=color, ms=11, mec='k', zorder=9,
                label=label if label not in seen else None)
        seen.add(label)
        label_inside(ax, ev['x'], ev['y'], f"{label} t={ev['t_s']:.0f} s", fontsize=7,
                     color=color)
    ax.set_xlim(x_min, x_max)
    ax.set_ylim(y_min, y_max)
    ax.set_xlabel('x [m] (map, east)')
    ax.set_ylabel('y [m] (map, north)')
    if tracks:
        handles += [Patch(color=c, alpha=0.25 if n == 'red' else 0.12,
                          label=f'{n} zone' + (' (the domain)' if n == 'red' else ''))
                    for n, c in reversed(ZONE_STYLE)]
    own, own_labels = ax.get_legend_handles_labels()
    ax.legend(own + handles, own_labels + [h.get_label() for h in handles], loc='upper left',
              fontsize=7, framealpha=0.85)
    ax.set_title(f'{scenario.name}: closed loop (domains at closest approach)')
    fig.tight_layout()
    place_labels(ax)
    return fig


def plot_trajectory(scenario, flown, tracks, plans, out: Path, events=(), colregs=()) -> Path:
    """The flown trajectory over the workspace, the plans (thin, under the track), each
    vessel's track and its domains at closest approach, and every judged event (collision,
    grounding, margin intrusion, red-zone entry) marked where it happened; the legend names
    each vessel's COLREG encounter (``colregs``: the summary's entries; a hard violation in
    red) and the zones; no two labels overlap (:func:`usv_tools.figures.place_labels`)."""
    from .figures import _plt

    fig = trajectory_figure(scenario, flown, tracks, plans, events=events, colregs=colregs)
    fig.savefig(out, dpi=110)
    _plt().close(fig)
    return out


def _num(v, spec: str) -> str:
    """``v`` formatted by ``spec``, or '—' when it is missing or not finite (a run stopped
    before its first state records no closest approach; JSON writes those as null)."""
    if not isinstance(v, (int, float)) or not math.isfinite(v):
        return '—'
    return format(v, spec)


def format_summary(s: dict) -> str:
    rows = [('reached goal', 'yes' if s.get('reached_goal') else 'NO'),
            ('travel time', f'{s.get("travel_time_s", float("nan")):.1f} s'),
            ('distance', f'{s.get("distance_m", float("nan")):.1f} m'),
            ('energy', f'{s.get("energy_J", float("nan")) / 1e6:.1f} MJ'),
            ('Σ P_i C_i', f'{s.get("sum_PiCi", float("nan")):.3e}'),
            ('DeltaTeta', f'{s.get("delta_teta", float("nan")):.2f}'),
            ('time stopped', f'{s.get("stop_time_s", float("nan")):.1f} s'),
            ('safe', 'yes' if s.get('safe') else 'NO'),
            ('collisions', str(s.get('collisions'))),
            ('groundings', str(s.get('groundings'))),
            ('margin intrusions', f'{s.get("margin_intrusions")} '
                                  f'({s.get("margin_time_s", 0.0):.1f} s inside)'),
            ('red-zone entries', f'{s.get("red_zone_entries")} '
                                 f'({s.get("red_zone_time_s", 0.0):.1f} s inside)')]
    for vid, c in sorted((s.get('cpa') or {}).items(), key=lambda kv: str(kv[0])):
        rows.append((f'closest approach V{vid}',
                     f'{_num(c.get("hull_m"), ".1f")} m hull to hull at t = '
                     f'{_num(c.get("hull_t_s"), ".0f")} s, '
                     f'{_num(c.get("centre_m"), ".1f")} m centre to centre'))
    for e in s.get('colregs') or ():
        if not e['risk']:
            rows.append((f'COLREG V{e["vessel"]}', f'{e["kind"]}, no risk of collision '
                                                    f'(CPA {_num(e.get("cpa_m"), ".0f")} m)'))
            continue
        turn = e['first_alteration'] or 'no alteration'
        rows.append((f'COLREG V{e["vessel"]}',
                     f'{e["kind"]}: passed {e["passed"]} side, first alteration {turn}'
                     + (f', crossed {e["crossed"]} of its bow' if e['crossed'] else '')
                     + f'; score {_num(e.get("score"), ".2f")}; violations: '
                     + (', '.join(e['violations']) or 'none')))
    if 'colreg_violations' in s:
        rows.append(('COLREG hard violations', f'{s["colreg_violations"]} encounter(s)'))
    rows.append(('replans', str(s.get('replans'))))
    med, p95 = s.get('replan_time_median_s'), s.get('replan_time_p95_s')
    rows.append(('replan time median / p95',
                 f'{med:.3f} s / {p95:.3f} s' if med is not None else '—'))
    if s.get('plan_delay_median_s') is not None:
        rows.append(('plans took effect after (median / max)',
                     f'{s["plan_delay_median_s"]:.2f} s / {s["plan_delay_max_s"]:.2f} s '
                     'of sim time'))
    lock = s.get('lockstep')
    if lock:
        rows.append(('lockstep holds', f'{lock["holds"]} ({lock["hold_wall_s"]:.1f} s wall, '
                                       f'{lock["timeouts"]} timed out)'))
    if s.get('planner_rss_max_MB'):
        rows.append(('planner resident memory (max)', f'{s["planner_rss_max_MB"]:.0f} MB'))
    w = max(len(r[0]) for r in rows)
    return '\n'.join(f'  {k:<{w}}  {v}' for k, v in rows)


def node_env(environ, domain: int | None) -> dict:
    """The nodes' environment: ``environ`` plus localhost discovery and the Fast DDS RMW
    unless set, and ``domain`` as ``ROS_DOMAIN_ID`` when that is unset or empty."""
    env = dict(environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    if not env.get('ROS_DOMAIN_ID') and domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    return env


def reserve_domain(stack: contextlib.ExitStack) -> int:
    """A ROS domain (1-100) of this run's own, reserved with ``domain_coordinator`` (as the
    test suite reserves its own) until ``stack`` closes or the process ends: two runs on one
    machine, or a test suite beside one, would otherwise hear each other's /plan and
    /usv/odom (two runs at once did: a simulator refused the other planner's plans)."""
    from domain_coordinator import domain_id

    return stack.enter_context(domain_id())


def auto_time_limit(scenario) -> float:
    """The default time limit [s sim]: twice the straight start-goal line at the slowest
    cruise speed (the planner often cruises at 2.5 m/s, the energy-optimal mode), at least
    5000 s."""
    from usv_interfaces_py.scenario import SPEED_MODES

    d = math.hypot(scenario.goal[0] - scenario.start[0], scenario.goal[1] - scenario.start[1])
    return max(5000.0, 2.0 * d / SPEED_MODES[1])


#: the simulator's time_limit range [s of sim time]
TIME_LIMIT_MAX = next(p.max for p in SIMULATOR_PARAMETERS if p.name == 'time_limit')
#: the Foxglove WebSocket protocol's usual port (the app's default connection)
FOXGLOVE_PORT = 8765
#: [Hz of sim time] the demo's state rate, the simulator node's default (fewer messages
#: make the loop faster per sim second, but each replan then plans from a later state and
#: the run is another one: docs/results.md, "The loop over DDS")
DEMO_PUBLISH_RATE = next(p.default for p in SIMULATOR_PARAMETERS if p.name == 'publish_rate')


def build_parser() -> Parser:
    """``usv_demo``'s arguments: every one with its unit, default and range; the numeric ranges
    are the nodes' own parameter ranges (``usv_planner.node.PARAMETERS``,
    ``usv_sim.node_config``), so a value the nodes would refuse is refused here, before
    anything starts."""
    plan = {p.name: p for p in PLANNER_PARAMETERS}
    it, rp, sd = plan['iterations'], plan['replan_period'], plan['seed']
    ap = Parser(prog='usv_demo', description=__doc__.split('\n\n')[0],
                epilog='Exit code 0: a safe arrival; 1: an unsafe or failed run; 2: a bad\n'
                'argument (one line naming it; nothing is started).')
    ap.add_argument('--scenario', default='config/workspace1.yaml', metavar='FILE',
                    help='scenario YAML: map, vessels, ship domain, weights (default '
                    '%(default)s)')
    ap.add_argument('--out', default='out/demo', type=writable_dir, metavar='DIR',
                    help='output directory, created if missing; must not hold bags already '
                    '(default %(default)s)')
    ap.add_argument('--algorithm', default='acols_oc', choices=ALGORITHMS,
                    help='optimizer (default %(default)s)')
    ap.add_argument('--real-time-factor', type=number(0.0, None, allow_inf=True),
                    default=0.0, metavar='N',
                    help='[sim s per wall s] pace of the simulator, >= 0; 0 or inf = as fast '
                    'as the loop goes (default %(default)s; in lockstep the outcome is the '
                    'same at any pace)')
    ap.add_argument('--time-limit', type=number(0.0, TIME_LIMIT_MAX), default=0.0,
                    metavar='S',
                    help=f'[s of sim time] end of the run, in [0, {TIME_LIMIT_MAX:.0f}]; 0 = '
                    'auto: twice the straight start-goal line at the slowest cruise speed '
                    '(2.5 m/s), at least 5000 s (default %(default)s)')
    ap.add_argument('--iterations', type=integer(int(it.min), int(it.max)), default=it.default,
                    metavar='N', help=f'optimizer iterations per replan, an integer in '
                    f'[{int(it.min)}, {int(it.max)}] (default %(default)s)')
    ap.add_argument('--replan-period', type=number(rp.min, rp.max), default=rp.default,
                    metavar='S', help=f'[s of sim time] between replans, in [{rp.min:g}, '
                    f'{rp.max:g}] (default %(default)s)')
    ap.add_argument('--seed', type=integer(int(sd.min), int(sd.max)), default=sd.default,
                    metavar='N', help=f'random seed of the planner (replan k uses seed + k) and '
                    f'the tracker noise, in [0, {int(sd.max)}] (default %(default)s)')
    ap.add_argument('--colregs', choices=('on', 'off'), default='on',
                    help='plan with COLREG roles (on) or the paper\'s symmetric ship domains '
                    '(off); the run is judged by the rules either way (default %(default)s)')
    ap.add_argument('--traffic', default='passive', choices=('passive', 'compliant', 'mixed'),
                    help='vessel behaviours (the simulator node\'s traffic parameter): as in '
                    'the scenario (passive), all give way to the USV by the rules '
                    '(compliant), odd ids do and even ids do not (mixed) (default %(default)s)')
    ap.add_argument('--publish-rate', type=number(0.05, 20.0), default=DEMO_PUBLISH_RATE,
                    metavar='HZ',
                    help='[Hz of sim time] rate of /clock, /usv/odom, /obstacles/tracks and '
                    '/usv/power, in [0.05, 20] (the simulator node\'s publish_rate; each '
                    'replan plans from the first state published after its time, so another '
                    'rate flies another run) (default %(default)s)')
    ap.add_argument('--wall-timeout', type=number(0.0, None, lo_open=True), default=900.0,
                    metavar='S', help='[s of wall time] stop the run after this long, > 0 '
                    '(default %(default)s)')
    ap.add_argument('--no-lockstep', action='store_true',
                    help='let the simulator run on while the planner plans (plans then take '
                    'effect when they arrive, real-time factor x the replan time later); by '
                    'default the simulator holds its clock at each replan until the planner '
                    'has reported it (its lockstep_period = --replan-period)')
    ap.add_argument('--foxglove', nargs='?', const=FOXGLOVE_PORT, default=None, type=port,
                    metavar='PORT',
                    help='serve the run live on the Foxglove WebSocket protocol '
                    f'(ws://HOST:PORT; PORT default {FOXGLOVE_PORT}, 0 = any free port); off '
                    'unless given')
    ap.add_argument('--foxglove-host', default='127.0.0.1', metavar='HOST',
                    help='address the --foxglove server listens on (default %(default)s: this '
                    'machine only; 0.0.0.0 = every interface, an explicit choice)')
    return ap


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The arguments, checked (one line and exit 2 for a bad one)."""
    args = build_parser().parse_args(argv)
    if math.isinf(args.real_time_factor):
        args.real_time_factor = 0.0  # the simulator node's "as fast as possible"
    return args


def start_live(args: argparse.Namespace, env: dict):
    """With ``--foxglove``: the live bridge (:class:`usv_tools.live.LiveBridge`) on the
    run's ROS domain, started before the nodes; None without it, False (after one line on
    stderr) when it cannot serve (the port taken, an address not of this machine)."""
    if args.foxglove is None:
        return None
    from .live import LiveBridge

    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE',
                          env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'))
    bridge = LiveBridge(host=args.foxglove_host, port=args.foxglove)
    try:
        bridge.start()
    except Exception as exc:  # a taken port, a foreign address: one line
        bridge.close()
        print(f'usv_demo: error: --foxglove {args.foxglove} --foxglove-host '
              f'{args.foxglove_host}: cannot serve ({" ".join(str(exc).split())})',
              file=sys.stderr)
        return False
    print(f'usv_demo: live on {bridge.url} (Foxglove app: Open connection, Foxglove '
          'WebSocket; layout docs/foxglove_layout.json)', file=sys.stderr)
    return bridge


def main(argv: list[str] | None = None) -> int:
    try:
        args = parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a bad argument (2, one line)
        return int(exc.code or 0)
    from usv_interfaces_py.scenario import ScenarioError, load_scenario, vessel_params_path
    from usv_interfaces_py.vessel import load_vessel_params

    try:
        scenario = load_scenario(args.scenario)
        params = load_vessel_params(vessel_params_path(scenario))
    except (ScenarioError, FileNotFoundError, ValueError) as exc:
        print(f'usv_demo: error: --scenario {args.scenario}: {exc}', file=sys.stderr)
        return 2
    from usv_sim.manoeuvring import check_grid_suits_vessel

    why = check_grid_suits_vessel(scenario.grid_resolution, params)
    if why:
        print(f'usv_demo: error: --scenario {args.scenario}: {why}', file=sys.stderr)
        return 2
    if args.time_limit == 0:
        args.time_limit = auto_time_limit(scenario)
    out = Path(args.out)
    sim_bag, planner_bag = out / 'simulator', out / 'planner'
    for bag in (sim_bag, planner_bag):
        if bag.exists():
            print(f'usv_demo: error: --out {out}: {bag} already exists (bags are never '
                  'overwritten); choose a new --out or remove it', file=sys.stderr)
            return 2
    out.mkdir(parents=True, exist_ok=True)
    scenario_path = str(Path(args.scenario).resolve())
    reservation = contextlib.ExitStack()  # held until the process ends
    env = node_env(os.environ, None if os.environ.get('ROS_DOMAIN_ID')
                   else reserve_domain(reservation))
    if not os.environ.get('ROS_DOMAIN_ID'):
        print(f'usv_demo: ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]} (its own; set ROS_DOMAIN_ID to '
              'choose one, e.g. to watch with ros2 topic echo)', file=sys.stderr)
    live = start_live(args, env)
    if live is False:
        return 2
    from usv_interfaces_py.process import ros_args

    gx, gy = scenario.goal
    # the run's identity: the simulator's lockstep counts only this planner's reports
    run_id = f'{scenario.name}:{time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())}:{os.getpid()}'
    planner_cmd = [sys.executable, '-m', 'usv_planner.node'] + ros_args({
        'scenario': scenario_path, 'use_sim_time': True, 'algorithm': args.algorithm,
        'iterations': args.iterations, 'replan_period': args.replan_period,
        'seed': args.seed, 'goal_x': gx, 'goal_y': gy, 'record': str(planner_bag),
        'run_id': run_id,
        'colregs': args.colregs == 'on'})
    sim_cmd = [sys.executable, '-m', 'usv_sim.node'] + ros_args({
        'scenario': scenario_path, 'real_time_factor': args.real_time_factor,
        'time_limit': args.time_limit, 'exit_on_finish': True, 'record': str(sim_bag),
        'summary_path': str(out / 'simulator_summary.json'), 'seed': args.seed,
        'run_id': run_id,
        'wait_for_plan': 600.0, 'wait_for_live': args.foxglove is not None,
        'traffic': args.traffic, 'publish_rate': args.publish_rate,
        'lockstep_period': 0.0 if args.no_lockstep else args.replan_period})
    logs = {name: open(out / f'{name}.log', 'w') for name in ('planner', 'simulator')}
    pace = (f'real-time factor {args.real_time_factor:g}' if args.real_time_factor > 0
            else 'as fast as possible')
    print(f'usv_demo: {scenario.name}, {args.algorithm}, {pace}; logs in {out}/*.log',
          file=sys.stderr)
    t0 = time.monotonic()
    nodes = NodeGroup()
    nodes.watch()
    stopped: Stopped | None = None
    rc_sim = None
    planner_rss = 0.0
    progress = None
    try:
        planner = nodes.start('planner', planner_cmd, env=env, stdout=logs['planner'],
                              stderr=subprocess.STDOUT)
        sim = nodes.start('simulator', sim_cmd, env=env, stdout=logs['simulator'],
                          stderr=subprocess.STDOUT)
        progress = Progress(args.time_limit, env)
        while True:
            planner_rss = max(planner_rss, rss_mb(planner.pid))
            rc_sim = sim.poll()
            if rc_sim is not None:
                break
            if planner.poll() is not None:
                print(f'usv_demo: planner_node exited early ({planner.returncode}); see '
                      f'{out}/planner.log', file=sys.stderr)
                break
            elapsed = time.monotonic() - t0
            if elapsed > args.wall_timeout:
                print('usv_demo: wall timeout; stopping', file=sys.stderr)
                break
            progress.show(elapsed)
            time.sleep(0.2)
    except (Stopped, KeyboardInterrupt) as exc:
        stopped = exc if isinstance(exc, Stopped) else Stopped(signal.SIGINT)
        print(f'usv_demo: {stopped} received; stopping the nodes and closing the bags',
              file=sys.stderr)
    finally:
        # the simulator first (it writes the summary), then the planner; repeats of a stop
        # signal only hurry this, and it returns when both nodes are gone (the domain stays
        # reserved until then)
        nodes.stop_all()
        if progress is not None:
            progress.close(time.monotonic() - t0)
        for f in logs.values():
            f.close()
        if live is not None:
            live.close(drain=True)  # the nodes are gone: serve what is still queued
            print(f'usv_demo: served live: {dict(sorted(live.counts.items()))}',
                  file=sys.stderr)
    if stopped is not None and stopped.signum != signal.SIGINT:
        return 128 + stopped.signum  # a supervisor's stop: down, nothing more
    if stopped is not None:  # Ctrl-C: the summary of what was flown, a second one ends it
        signal.signal(signal.SIGINT, lambda *_: sys.exit(130))
    wall = time.monotonic() - t0
    summary_file = out / 'simulator_summary.json'
    if not summary_file.exists():
        print(f'usv_demo: the simulator wrote no summary (exit {sim.returncode}); see '
              f'{out}/simulator.log', file=sys.stderr)
        return 1
    summary = json.loads(summary_file.read_text())
    summary.update(replan_stats(planner_bag))
    summary.update(plan_delays(sim_bag))
    summary['wall_time_s'] = wall
    summary['planner_rss_max_MB'] = planner_rss
    summary['safe'] = bool(summary.get('safe'))  # the simulator's judgement, on the hulls
    (out / 'summary.json').write_text(json.dumps(summary, indent=1))
    flown, tracks, plans = read_run(sim_bag, planner_bag)
    plot_trajectory(scenario, flown, tracks, plans, out / 'trajectory.png',
                    events=summary.get('events') or (), colregs=summary.get('colregs') or ())
    print(f'\n{scenario.name}: closed loop with {args.algorithm} ({wall:.0f} s wall)\n')
    print(format_summary(summary))
    print(f'\nwrote {out}/summary.json, {out}/trajectory.png, bags {sim_bag} and {planner_bag}')
    if not summary['safe']:
        print(f'usv_demo: not a safe arrival (reached goal: {summary.get("reached_goal")}, '
              f'collisions: {summary.get("collisions")}, groundings: '
              f'{summary.get("groundings")}, margin intrusions: '
              f'{summary.get("margin_intrusions")}, red-zone entries: '
              f'{summary.get("red_zone_entries")})', file=sys.stderr)
    if stopped is not None:
        return 130
    return 0 if summary['safe'] else 1


if __name__ == '__main__':
    sys.exit(main())
