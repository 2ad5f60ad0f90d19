"""Re-fly one run of bench_untuned with a record of every replan, and plot it.

Run: .venv/bin/python bench/diag_untuned.py out/untuned/untuned_0000.yaml 0 [--zoom 1500]
     [--t0 T --t1 T]  (writes out/untuned/fail_<world>_<seed>.png and prints a replan log)

The loop is ``bench_closed_loop.closed_loop``'s, step for step (the script asserts that the
summary's counts equal closed_loop's), with the USV's pose, the vessels and each replan
(kept / committed / escape / no plan, the plan's start, its objective) recorded.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from bench_closed_loop import COUNTS, closed_loop
from bench_untuned import default_opts, time_limit_for
from usv_interfaces_py.domain import domain_axes, domain_outline
from usv_interfaces_py.scenario import load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner.flight import FlightParams, FlightPlanner, vessel_defaults
from usv_planner.replanner import Replanner
from usv_sim.simulation import Simulation

ROOT = Path(__file__).resolve().parent.parent


def record(path: str, seed: int, opts: dict) -> dict:
    sc = load_scenario(path)
    params = load_vessel_params(vessel_params_path(sc))
    sim = Simulation(sc, params, rng=np.random.default_rng(seed), sigma_pos=0.0, sigma_vel=0.0)
    margin, radius = vessel_defaults(params)
    rp = Replanner(sc, algorithm=opts['algorithm'], iterations_per_replan=opts['iterations'],
                   seed=seed, escape_scale=opts['escape_scale'], margin_m=margin,
                   time_margin_s=opts['time_margin'])
    fp = FlightPlanner(rp, FlightParams(commit_horizon_s=opts['commit_horizon'],
                                        replace_margin=opts['replace_margin'],
                                        deviation_m=opts['deviation'], turn_radius_m=radius))
    fp.warmup()
    steps = int(round(opts['period'] / sim.dt))
    log, traj, ves = [], [], []
    k = 0
    while sim.time < opts['time_limit'] and not sim.encounters.reached_goal:
        eta, nu = sim.pose, sim.body_velocity
        tr = sim.planner_tracks()
        fl = fp.replan(sim.time, [*eta, *nu], tr, None, sc.goal, index=k)
        k += 1
        rec = dict(t=sim.time, x=float(eta[0]), y=float(eta[1]), yaw=float(eta[2]),
                   u=float(nu[0]), ok=fl.ok, kept=bool(fl.kept), committed=bool(fl.committed),
                   escape=bool(fl.result.escape), error=fl.result.error,
                   objective=float(fl.result.objective), dev=float(fl.deviation_m),
                   feasible=bool(fl.result.feasible),
                   plan=None if not fl.ok else np.array(fl.path), applied=False)
        if fl.ok and not fl.kept:
            sim.set_plan(fl.path)
            rec['applied'] = True
        log.append(rec)
        for i in range(steps):
            sim.step()
            if i % 20 == 0:
                p = sim.pose
                traj.append((sim.time, p[0], p[1], p[2], sim.body_velocity[0]))
                ves.append(sim.vessels().copy())
            if sim.encounters.reached_goal:
                break
    return dict(summary=sim.summary(), log=log, traj=np.array(traj), ves=ves, sc=sc,
                margin=margin, radius=radius)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('scenario')
    ap.add_argument('seed', type=int)
    ap.add_argument('--zoom', type=float, default=1500.0, help='[m] half-width of the zoom')
    ap.add_argument('--window', type=float, default=300.0, help='[s] log lines around the event')
    ap.add_argument('--event', type=int, default=0, help='which event to centre on')
    ap.add_argument('--check', action='store_true', help="compare with closed_loop's summary")
    a = ap.parse_args(argv)
    opts = default_opts(time_limit_for(Path(a.scenario), 4000.0))
    t0 = time.perf_counter()
    r = record(a.scenario, a.seed, opts)
    s, sc = r['summary'], r['sc']
    if a.check:
        ref = closed_loop(a.scenario, a.seed, opts)
        for c in COUNTS + ('reached_goal', 'travel_time_s'):
            assert ref[c] == s[c], (c, ref[c], s[c])
        print('same summary as closed_loop')
    print(f'{sc.name} seed {a.seed}: safe {s["safe"]}, reached {s["reached_goal"]} at '
          f'{s["travel_time_s"]:.0f} s; ' + ', '.join(f'{c} {s[c]}' for c in COUNTS)
          + f'; {time.perf_counter() - t0:.0f} s wall')
    for e in s['events']:
        print('event', e)
    for k, c in s['cpa'].items():
        print(f'cpa V{k}: hull {c["hull_m"]:.0f} m @ {c["hull_t_s"]}, centre {c["centre_m"]:.0f}'
              f' m @ {c["centre_t_s"]}')
    ev = s['events'][a.event] if s['events'] else None
    te = ev['t_s'] if ev else s['travel_time_s']
    vid = ev['id'] if ev and ev['kind'] in ('red_zone', 'collision') else None
    traj, ves = r['traj'], r['ves']
    # the vessel of the event: relative geometry over time
    if vid is not None:
        print(f'\nvessel {vid} relative to the USV (every 20 s, window {a.window:.0f} s):')
        print('  t [s] | USV x, y, hdg [deg], u [m/s] | vessel x, y, hdg, v | dist [m] | '
              'bearing from USV bow [deg] | zone')
        from usv_sim.encounter import zone_of
        for (t, x, y, yaw, u), rows in zip(traj, ves):
            if abs(t - te) > a.window or int(round(t)) % 20:
                continue
            row = rows[rows[:, 0] == vid][0]
            dx, dy = x - row[1], y - row[2]
            d = math.hypot(dx, dy)
            brg = math.degrees(math.remainder(math.atan2(-dy, -dx) - yaw, math.tau))
            z = zone_of(dx, dy, row[5], row[6], row[7], row[8], sc.ship_domain)
            print(f'  {t:6.0f} | {x:7.0f} {y:7.0f} {math.degrees(yaw):6.0f} {u:4.1f} | '
                  f'{row[1]:7.0f} {row[2]:7.0f} {math.degrees(row[5]):6.0f} {row[6]:3.1f} | '
                  f'{d:6.0f} | {brg:6.0f} | {"white green blue red".split()[z]}')
    print(f'\nreplans within {a.window:.0f} s of t = {te:.0f} s:')
    for rec in r['log']:
        if abs(rec['t'] - te) > a.window:
            continue
        what = ('NO PLAN' if not rec['ok'] else 'kept' if rec['kept'] else
                'committed' if rec['committed'] else 'from state')
        extra = ''
        if rec['applied']:
            pl = rec['plan']
            extra = (f'; plan {len(pl)} rows to t={pl[-1, 0]:.0f}, speeds '
                     f'{sorted(set(np.round(pl[:, 4], 1)))}')
        print(f'  t={rec["t"]:6.0f} USV ({rec["x"]:.0f}, {rec["y"]:.0f}) u={rec["u"]:.1f} '
              f'dev={rec["dev"]:.0f}: {what}{" ESCAPE" if rec["escape"] else ""}'
              f' obj={rec["objective"]:.3g} feas={rec["feasible"]}'
              f'{"; err: " + rec["error"] if rec["error"] else ""}{extra}')
    # plot
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle
    fig, axes = plt.subplots(1, 2, figsize=(16, 8))
    x0, x1, y0, y1 = sc.bounds
    for ax, zoom in zip(axes, (None, a.zoom)):
        for cx, cy, rr in sc.static_obstacles:
            ax.add_patch(Circle((cx, cy), rr, color='tan'))
            ax.add_patch(Circle((cx, cy), rr + r['margin'], fill=False, ls=':', color='brown'))
        ax.plot(traj[:, 1], traj[:, 2], 'b-', lw=1.5, label='USV')
        ax.plot(*sc.start[:2], 'go')
        ax.plot(*sc.goal, 'r*', ms=14)
        ids = ves[0][:, 0] if len(ves) else []
        for j, i in enumerate(ids):
            xy = np.array([rows[rows[:, 0] == i][0, 1:3] for rows in ves])
            ax.plot(xy[:, 0], xy[:, 1], '-', lw=0.8, color=f'C{(j + 1) % 10}')
            ax.text(xy[0, 0], xy[0, 1], f'V{int(i)}', color=f'C{(j + 1) % 10}')
        # the moment of the event: USV, vessels, domains
        kk = int(np.argmin(np.abs(traj[:, 0] - te))) if len(traj) else 0
        if len(traj):
            ax.plot(traj[kk, 1], traj[kk, 2], 'bs', ms=6)
            for j, row in enumerate(ves[kk]):
                ax.plot(row[1], row[2], 'k^')
                ax_ = domain_axes(row[6], row[7], row[8], sc.ship_domain)
                ax.plot(*domain_outline(row[1], row[2], row[5], ax_).T, 'r-', lw=0.8)
                ax.plot(*domain_outline(row[1], row[2], row[5], ax_, 1.0).T, 'r-', lw=0.8)
        # plans applied in the last 200 s before the event
        for rec in r['log']:
            if rec['applied'] and te - 200 <= rec['t'] <= te:
                pl = rec['plan']
                ax.plot(pl[:, 1], pl[:, 2], '--', lw=0.8, alpha=0.7)
                ax.plot(rec['x'], rec['y'], 'c.', ms=4)
        for e in s['events']:
            ax.plot(e['x'], e['y'], 'rx', ms=8)
        if zoom and ev:
            ax.set_xlim(ev['x'] - zoom, ev['x'] + zoom)
            ax.set_ylim(ev['y'] - zoom, ev['y'] + zoom)
        else:
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
        ax.set_aspect('equal')
        ax.grid(alpha=0.3)
    axes[0].set_title(f'{sc.name} seed {a.seed}: ' + ', '.join(f'{c} {s[c]}' for c in COUNTS))
    axes[1].set_title(f'event {a.event}: {ev["kind"] if ev else "-"} t={te:.0f} s '
                      f'(square = USV, triangles + red = vessels & domains then; dashed = plans '
                      'applied in the 200 s before)', fontsize=8)
    out = ROOT / 'out' / 'untuned' / f'fail_{sc.name.split("_")[-1]}_{a.seed}.png'
    if a.event:
        out = out.with_name(out.stem + f'_e{a.event}.png')
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print('wrote', out)


if __name__ == '__main__':
    main()
