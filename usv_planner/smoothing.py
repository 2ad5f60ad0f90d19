"""Curvature-bounded paths from the optimizer's grid paths (SPEC §7 "Flyable output").

A grid path (rows ``(t [s], x [m], y [m], heading [rad], speed [m/s])``, row k's speed the
speed of the step from row k-1 to row k, a stop a repeated point) has sharp corners that a
ship cannot fly: Fossen's LOS guidance (Handbook 2011, §10.3; MSS ``LOSchi.m``) switches
waypoints inside an acceptance radius and needs legs longer than it. :func:`smooth_path`
replaces every corner by a circular fillet of radius ``radius_m`` [m] tangent to both legs,
shrunk where the legs are short (its tangent length R tan(dtheta/2) uses at most half of the
straight run on either side, so fillets never overlap and each one can be undone alone).
Arcs are sampled every ``spacing_m`` [m]; the path is re-stamped from its chord lengths and
its legs' speeds. :func:`flyable_path` then re-checks clearance (islands + margin, vessels'
red zones at the new stamps) and keeps the grid corner wherever a fillet breaks it, the way
Nav2 Smac's smoother falls back to the last collision-free path when smoothing collides.

Conventions of the output (same row format as the input):

* straight parts are kept and every input vertex that is not inside a fillet is an output
  row; arcs are sampled at equal angles with an even number of pieces, so the arc midpoint
  (the point nearest the grid corner) is an output row;
* speed of an output segment: on a straight part, the speed of the grid leg it lies on; on a
  fillet around corner k, the speed of the leg arriving at k (row k) for the first half of
  the arc and the speed of the leg leaving it (row k+1) for the second half;
* heading of a row: the path tangent at that row, arriving (a kept corner's row has the
  incoming leg's heading, the next row the outgoing one); row 0 keeps the input's heading;
* stops are kept exactly: the repeated point is emitted with the stop's duration, and no
  fillet is built at a vertex next to a zero-length step (the path arrives along its leg,
  waits, and leaves along the next leg from the same point);
* ``leg`` (``return_index=True``): for each output row, the input row k whose step it lies
  on (row 0 -> 0; first half of corner k's fillet -> k, second half -> k + 1); so "the
  smoothed path up to grid row k" is ``out[leg <= k]``, which ends at row k itself or, for a
  filleted corner, at its arc midpoint.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py.domain import zone_at

__all__ = ['smooth_path', 'fillet_radii', 'turn_radii', 'min_turn_radius', 'clearance_ok',
           'flyable_path']

_EPS_LEN = 1e-6  # [m] shorter steps are stops
_EPS_ANG = 1e-6  # [rad] smaller heading changes are straight on


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _check_rows(rows) -> np.ndarray:
    r = np.asarray(rows, dtype=float)
    if r.ndim != 2 or r.shape[1] != 5 or r.shape[0] < 1:
        raise ValueError(f'rows of shape {r.shape}: need (k >= 1, 5) rows (t, x, y, heading, '
                         'speed)')
    if not np.all(np.isfinite(r)):
        raise ValueError('rows: need finite numbers')
    return r


class _Geometry:
    """Legs, corners and fillet sizes of one grid path (independent of which are kept)."""

    def __init__(self, rows: np.ndarray, radius_m: float):
        n = rows.shape[0]
        self.n = n
        p = rows[:, 1:3]
        seg = p[1:] - p[:-1]
        self.length = np.hypot(seg[:, 0], seg[:, 1])  # leg i+1 (from row i to row i+1)
        self.moving = self.length > _EPS_LEN
        self.psi = np.arctan2(seg[:, 1], seg[:, 0])
        dur = np.diff(rows[:, 0])
        speed = rows[1:, 4].copy()
        for i in np.flatnonzero(self.moving & ~(speed > 0)):
            if not dur[i] > 0:
                raise ValueError(f'row {i + 1}: a step of {self.length[i]:.6g} m with speed '
                                 f'{rows[i + 1, 4]!r} and duration {dur[i]!r} s')
            speed[i] = self.length[i] / dur[i]
        self.speed = speed
        self.duration = dur
        self.s = np.concatenate(([0.0], np.cumsum(self.length)))
        # corners: interior vertices between two moving legs whose heading changes
        turn = np.zeros(n)
        corner = np.zeros(n, dtype=bool)
        for j in range(1, n - 1):
            if self.moving[j - 1] and self.moving[j]:
                d = _wrap(self.psi[j] - self.psi[j - 1])
                if abs(d) > _EPS_ANG:
                    turn[j], corner[j] = d, True
        self.turn = turn
        self.corner = corner
        brk = corner.copy()
        brk[0] = brk[n - 1] = True
        if n > 1:
            brk[:-1] |= ~self.moving
            brk[1:] |= ~self.moving
        idx = np.flatnonzero(brk)
        self.tangent = np.zeros(n)
        self.radius = np.full(n, math.inf)
        for j in np.flatnonzero(corner):
            k = np.searchsorted(idx, j)
            before = self.s[j] - self.s[idx[k - 1]]
            after = self.s[idx[k + 1]] - self.s[j]
            half = math.tan(0.5 * abs(turn[j]))
            t = min(radius_m * half, 0.5 * before, 0.5 * after)
            self.tangent[j] = t
            self.radius[j] = t / half


def fillet_radii(rows, radius_m: float) -> np.ndarray:
    """Radius [m] of the fillet :func:`smooth_path` builds at each input row (inf where it
    builds none: endpoints, straight-on vertices, stops); ``radius_m`` where the legs
    allow, smaller where half the straight run on either side is too short."""
    return _Geometry(_check_rows(rows), float(radius_m)).radius.copy()


def _smooth(rows: np.ndarray, radius_m: float, spacing_m: float, keep=frozenset()):
    """Smoothed rows, their ``leg`` index, and per output row the corner whose fillet the
    segment arriving at it lies on (-1 on straight parts and stops)."""
    g = _Geometry(rows, radius_m)
    n = g.n
    pts: list[tuple[float, float, float, float, float]] = []  # x, y, heading, speed, dt
    leg: list[int] = []
    fil: list[int] = []
    x0, y0 = rows[0, 1], rows[0, 2]
    pts.append((x0, y0, rows[0, 3], rows[0, 4], 0.0))
    leg.append(0)
    fil.append(-1)

    def emit(x, y, heading, speed, i, f, dt=None):
        px, py = pts[-1][0], pts[-1][1]
        if dt is None:
            dt = math.hypot(x - px, y - py) / speed
        pts.append((x, y, heading, speed, dt))
        leg.append(i)
        fil.append(f)

    corners = [j for j in np.flatnonzero(g.corner) if j not in keep and g.tangent[j] > 0]
    f = 0
    s_cur = 0.0
    for i in range(1, n):
        a, b = g.s[i - 1], g.s[i]
        if not g.moving[i - 1]:  # a stop: same point, its own duration
            emit(rows[i, 1], rows[i, 2], pts[-1][2], rows[i, 4], i, -1, g.duration[i - 1])
            continue
        psi_i = g.psi[i - 1]
        ux, uy = math.cos(psi_i), math.sin(psi_i)
        while f < len(corners) and g.s[corners[f]] - g.tangent[corners[f]] < b - _EPS_LEN:
            j = corners[f]
            t, r, d = g.tangent[j], g.radius[j], g.turn[j]
            s_a = g.s[j] - t
            if s_a > s_cur + _EPS_LEN:  # straight up to the tangent point (on this leg)
                q = s_a - a
                emit(rows[i - 1, 1] + q * ux, rows[i - 1, 2] + q * uy, psi_i, g.speed[i - 1],
                     i, -1)
            psi_a = g.psi[j - 1]
            vx, vy = rows[j, 1], rows[j, 2]
            ax, ay = vx - t * math.cos(psi_a), vy - t * math.sin(psi_a)
            sg = 1.0 if d > 0 else -1.0
            cx, cy = ax - sg * r * math.sin(psi_a), ay + sg * r * math.cos(psi_a)
            pieces = 2 * max(1, math.ceil(r * abs(d) / (2.0 * spacing_m) - 1e-9))
            for k in range(1, pieces + 1):
                psi = psi_a + d * k / pieces
                first = 2 * k <= pieces
                emit(cx + sg * r * math.sin(psi), cy - sg * r * math.cos(psi), _wrap(psi),
                     g.speed[j - 1] if first else g.speed[j], j if first else j + 1, j)
            s_cur = g.s[j] + t
            f += 1
        if s_cur < b - _EPS_LEN:
            emit(rows[i, 1], rows[i, 2], psi_i, g.speed[i - 1], i, -1)
            s_cur = b
    out = np.array(pts)
    res = np.empty((out.shape[0], 5))
    res[:, 0] = rows[0, 0] + np.cumsum(out[:, 4])
    res[:, 1:5] = out[:, 0:4]
    if n > 1:  # the goal exactly (the last leg ends at it, unless a float drifted)
        res[-1, 1:3] = rows[-1, 1:3]
    return res, np.array(leg, dtype=np.int64), np.array(fil, dtype=np.int64)


def smooth_path(rows, radius_m: float, *, spacing_m: float = 10.0, keep_corners=(),
                return_index: bool = False):
    """Curvature-bounded version of a grid path (see the module docstring).

    Args:
        rows: (k, 5) grid path ``(t [s], x [m], y [m], heading [rad], speed [m/s])``.
        radius_m: fillet radius [m] (> 0), e.g. the vessel's turning radius.
        spacing_m: arc sampling [m] (> 0).
        keep_corners: input row indices whose grid corner is kept (no fillet).
        return_index: also return ``leg`` (see the module docstring).

    Returns:
        (m, 5) rows starting at ``rows[0]`` (same t, x, y) and ending at the goal, or
        ``(rows, leg)`` with ``return_index``.

    Raises:
        ValueError: malformed rows, radius or spacing not > 0, or a moving step with no
            speed and no duration.
    """
    r = _check_rows(rows)
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ValueError(f'radius_m = {radius_m!r}: need a finite radius > 0 [m]')
    if not (math.isfinite(spacing_m) and spacing_m > 0):
        raise ValueError(f'spacing_m = {spacing_m!r}: need a finite spacing > 0 [m]')
    out, leg, _ = _smooth(r, float(radius_m), float(spacing_m),
                          frozenset(int(k) for k in keep_corners))
    return (out, leg) if return_index else out


def turn_radii(rows) -> np.ndarray:
    """Radius [m] of the circle through rows i-1, i, i+1 for each row (inf at the ends, on
    straight runs and next to zero-length steps). Exactly the fillet radius inside a
    sampled arc, larger where an arc meets a straight part, small at a kept corner."""
    r = _check_rows(rows)
    out = np.full(r.shape[0], math.inf)
    p = r[:, 1:3]
    for i in range(1, r.shape[0] - 1):
        a, b, c = p[i] - p[i - 1], p[i + 1] - p[i], p[i + 1] - p[i - 1]
        la, lb, lc = math.hypot(*a), math.hypot(*b), math.hypot(*c)
        if la <= _EPS_LEN or lb <= _EPS_LEN:
            continue
        cross = abs(a[0] * b[1] - a[1] * b[0])
        if cross > 1e-12 * la * lb:
            out[i] = la * lb * lc / (2.0 * cross)
    return out


def min_turn_radius(rows) -> float:
    """Smallest :func:`turn_radii` of a path [m] (inf when it has no turn)."""
    t = turn_radii(rows)
    return float(t.min()) if t.size else math.inf


def _segment_circle_clear(x0, y0, x1, y1, obstacles: np.ndarray, margin_m: float) -> bool:
    if obstacles.shape[0] == 0:
        return True
    dx, dy = x1 - x0, y1 - y0
    l2 = dx * dx + dy * dy
    ox, oy, rad = obstacles[:, 0], obstacles[:, 1], obstacles[:, 2]
    f = np.zeros_like(ox) if l2 == 0 else np.clip(((ox - x0) * dx + (oy - y0) * dy) / l2, 0, 1)
    dist = np.hypot(x0 + f * dx - ox, y0 + f * dy - oy)
    return bool(np.all(dist > rad + margin_m))


def clearance_ok(rows, static_obstacles, margin_m: float, vessels_packed, zone_p, blue2: float,
                 green2: float, *, t_offset: float = 0.0, sample_m: float = 5.0,
                 min_samples: int = 8) -> np.ndarray:
    """Whether each segment (row i -> row i+1) of a path keeps clear, (k-1,) bool.

    Static: the segment's exact distance to every island ``[x, y, radius]`` [m] must exceed
    radius + ``margin_m``. Vessels: the segment is sampled at ``max(min_samples, its length
    or the distance the fastest vessel covers meanwhile / sample_m)`` points, end points
    included, and no sample may be in a red zone (:func:`usv_interfaces_py.domain.zone_at` at time
    ``t - t_offset`` [s], the time the packed vessel positions refer to).
    """
    r = _check_rows(rows)
    obs = np.asarray(static_obstacles, dtype=float).reshape(-1, 3)
    ves = np.ascontiguousarray(vessels_packed, dtype=float)
    zp = np.ascontiguousarray(zone_p, dtype=float)
    vmax = float(np.max(np.hypot(ves[:, 2], ves[:, 3]))) if ves.shape[0] else 0.0
    ok = np.ones(max(0, r.shape[0] - 1), dtype=bool)
    for i in range(r.shape[0] - 1):
        t0, x0, y0 = r[i, 0], r[i, 1], r[i, 2]
        t1, x1, y1 = r[i + 1, 0], r[i + 1, 1], r[i + 1, 2]
        if not _segment_circle_clear(x0, y0, x1, y1, obs, margin_m):
            ok[i] = False
            continue
        if ves.shape[0] == 0:
            continue
        span = max(math.hypot(x1 - x0, y1 - y0), vmax * (t1 - t0))
        k = max(int(min_samples), math.ceil(span / sample_m))
        for q in range(k + 1):
            f = q / k
            red, _ = zone_at(x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                             t0 + f * (t1 - t0) - t_offset, ves, zp, blue2, green2)
            if red:
                ok[i] = False
                break
    return ok


def flyable_path(grid_rows, radius_m: float, static_obstacles, margin_m: float, vessels_packed,
                 zone_p, blue2: float, green2: float, *, spacing_m: float = 10.0,
                 t0: float = 0.0, return_index: bool = False):
    """Smooth a grid path and keep the grid corner wherever a fillet breaks clearance.

    Repeats until nothing changes: smooth (with the kept corners), check every segment
    (:func:`clearance_ok`, vessels at ``t - t0``), and for each failing segment keep the
    grid corner of the fillet it lies on; a failing straight segment whose grid leg was clear
    at the grid's own stamps (so it fails because smoothing made the ship early) keeps the
    nearest fillet before it, which restores the grid's timing step by step. Segments that
    fail in the grid path too are left as they are (the optimizer's path is what it is).

    Returns:
        ``(rows, kept)``: the (m, 5) path and how many corners kept their grid corner; with
        ``return_index`` also ``leg`` (see :func:`smooth_path`).
    """
    r = _check_rows(grid_rows)
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ValueError(f'radius_m = {radius_m!r}: need a finite radius > 0 [m]')
    args = (static_obstacles, margin_m, vessels_packed, zone_p, blue2, green2)
    grid_ok = clearance_ok(r, *args, t_offset=t0)
    keep: set[int] = set()
    while True:
        out, leg, fil = _smooth(r, float(radius_m), float(spacing_m), frozenset(keep))
        ok = clearance_ok(out, *args, t_offset=t0)
        new: set[int] = set()
        for m in np.flatnonzero(~ok) + 1:  # the segment arriving at row m
            if fil[m] >= 0:
                new.add(int(fil[m]))
            elif grid_ok[leg[m] - 1]:
                before = fil[:m][fil[:m] >= 0]
                if before.size:
                    new.add(int(before.max()))
        new -= keep
        if not new:
            break
        keep |= new
    return (out, len(keep), leg) if return_index else (out, len(keep))
