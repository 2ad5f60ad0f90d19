"""The planner's *output* fingerprint: what it plans for fixed inputs and seeds.

A recorded bag (``planner_node``, ``record:=DIR``) stores the fingerprint of the planner
that recorded it; ``usv_replay`` computes it again for the planner it replays into. Equal
fingerprints mean that planner plans as the recorded one did on the fingerprint's inputs,
so the replayed plans must be identical; different ones mean the planner's behaviour
changed (the bag is stale: re-record it, ``scripts/make_test_bags.py`` for ``test/data``).
Unlike a hash of the source files, a formatting or refactoring change that plans the same
keeps the fingerprint, and so the bags.

The inputs are fixed by the base scenario: :data:`REPLANS` replans ``replan_period`` apart,
through the same :meth:`FlightPlanner.replan` call the node makes, from the scenario's start
and then from where the previous plan puts the USV (the last one displaced by
:data:`DISPLACEMENT_CELLS` grid cells, off the plan in force), with the scenario's vessels
as tracks moved at constant velocity and its islands as the static obstacles. The
fingerprint hashes each published path rounded to :data:`DECIMALS` decimals.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from typing import Any, Protocol

import numpy as np

from usv_interfaces_py.scenario import Scenario
from usv_interfaces_py.tracks import Track

__all__ = ['DECIMALS', 'DISPLACEMENT_CELLS', 'MAX_ITERATIONS', 'REPLANS', 'config_fingerprint',
           'fingerprint_inputs', 'output_fingerprint']

#: replans per fingerprint (the first from the start, then along the plan in force)
REPLANS = 4
#: the last replan's USV is this many grid cells off the plan in force (-y)
DISPLACEMENT_CELLS = 2.0
#: paths are hashed rounded to this many decimals ([s], [m], [rad], [m/s]); a float
#: reordering in the last bits keeps the fingerprint, as ``usv_replay`` calls such plans
#: identical (atol 1e-6)
DECIMALS = 6
#: the fingerprint plans with at most this many iterations per replan (it runs at every
#: recording's start and every replay)
MAX_ITERATIONS = 50


class _Planner(Protocol):
    def replan(self, now_s: float, state: Any, tracks: Any = None, static: Any = None,
               goal: Any = None, *, tracks_stamp_s: float | None = None,
               index: int | None = None) -> Any: ...


def _tracks(base: Scenario, t: float) -> np.ndarray:
    """The scenario's vessels as tracks ``[x, y, vx, vy, length, beam, id]`` at ``t`` [s]
    (straight on at constant velocity)."""
    out = np.zeros((len(base.vessels), len(Track)))
    for row, v in zip(out, base.vessels):
        vx, vy = v.speed * math.cos(v.heading), v.speed * math.sin(v.heading)
        row[[Track.X, Track.Y, Track.VX, Track.VY]] = v.x + vx * t, v.y + vy * t, vx, vy
        row[[Track.LENGTH, Track.BEAM, Track.ID]] = v.length, v.beam, v.id
    return out


def _on_path(path: np.ndarray, t: float) -> np.ndarray:
    """State ``[x, y, yaw, u, v, r]`` where ``path`` puts the USV at ``t`` (linear in time;
    heading and speed of the row it is on)."""
    ts = path[:, 0]
    x = float(np.interp(t, ts, path[:, 1]))
    y = float(np.interp(t, ts, path[:, 2]))
    i = min(max(int(np.searchsorted(ts, t, side='right')) - 1, 0), len(path) - 1)
    return np.array([x, y, path[i, 3], path[i, 4], 0.0, 0.0])


def fingerprint_inputs(base: Scenario, k: int, now_s: float,
                       previous: np.ndarray | None) -> dict[str, Any]:
    """The inputs of fingerprint replan ``k`` at ``now_s`` [s] (``previous``: the path in
    force, or None / empty for the scenario's start)."""
    if previous is None or len(previous) == 0:
        x, y, heading, speed = base.start
        state = np.array([x, y, heading, speed, 0.0, 0.0])
    else:
        state = _on_path(previous, now_s)
    if k == REPLANS - 1:
        state[1] -= DISPLACEMENT_CELLS * base.grid_resolution
    return dict(now_s=now_s, state=state, tracks=_tracks(base, now_s),
                static=np.asarray(base.static_obstacles, dtype=np.float64).reshape(-1, 3),
                goal=base.goal, tracks_stamp_s=now_s, index=k)


def output_fingerprint(planner: _Planner, base: Scenario, *, period_s: float) -> str:
    """sha256 (16 hex digits) of the paths a fresh ``planner`` (a FlightPlanner on
    ``base``) outputs for :func:`fingerprint_inputs`, replans ``period_s`` [s] apart."""
    if not (math.isfinite(period_s) and period_s > 0):
        raise ValueError(f'period_s = {period_s!r}: must be a finite number > 0 [s]')
    h = hashlib.sha256()
    path: np.ndarray | None = None
    for k in range(REPLANS):
        inp = fingerprint_inputs(base, k, k * period_s, path)
        flight = planner.replan(inp['now_s'], inp['state'], inp['tracks'], inp['static'],
                                inp['goal'], tracks_stamp_s=inp['tracks_stamp_s'],
                                index=inp['index'])
        out = np.round(np.ascontiguousarray(flight.path, dtype=np.float64), DECIMALS) + 0.0
        h.update(f'{k}:{out.shape}'.encode())
        h.update(out.tobytes())
        if len(out):
            path = out
    return h.hexdigest()[:16]


def config_fingerprint(config: Any, base: Scenario | None = None) -> str:
    """:func:`output_fingerprint` of the planner a ``PlannerConfig`` describes (on ``base``,
    default ``config.load_scenario()``), made reproducible: no time budget, no dropped
    replans, at most :data:`MAX_ITERATIONS` iterations."""
    config = dataclasses.replace(config, time_budget=0.0, drop_late_replans=False,
                                 iterations=min(config.iterations, MAX_ITERATIONS), record='')
    base = config.load_scenario() if base is None else base
    return output_fingerprint(config.flight_planner(base), base, period_s=config.replan_period)
