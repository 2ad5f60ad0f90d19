"""The scenario's moving vessels: constant velocity or along a route, with tracker noise.

Each vessel starts at (x, y) [m] with heading [rad, ENU] and speed [m/s]. Without a route it
keeps its velocity; with a route it sails at its speed through the route's waypoints in
order and then keeps the last leg's velocity. :meth:`Traffic.tracks` returns what a tracker
would publish: positions and velocities with optional Gaussian noise (sigma_pos [m],
sigma_vel [m/s]) from a seeded :class:`numpy.random.Generator` passed in.
"""

from __future__ import annotations

import bisect
import math
from typing import Sequence

import numpy as np

__all__ = ['Traffic', 'TRACK_COLUMNS']

#: Columns of :meth:`Traffic.states` and :meth:`Traffic.tracks`.
TRACK_COLUMNS = ('id', 'x', 'y', 'vx', 'vy', 'heading', 'speed', 'length', 'beam')


class _Route:
    """Polyline start -> waypoints, traversed at constant speed, extrapolated after the end."""

    def __init__(self, x: float, y: float, heading: float, speed: float,
                 route: Sequence[Sequence[float]]):
        pts = np.array([(x, y)] + [tuple(p) for p in route], dtype=float)
        keep = [0] + [i for i in range(1, len(pts)) if np.hypot(*(pts[i] - pts[i - 1])) > 1e-9]
        self.pts = pts[keep]
        seg = np.diff(self.pts, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.speed = speed
        if len(self.seg_len):
            last = seg[-1] / self.seg_len[-1]
            self.headings = np.arctan2(seg[:, 1], seg[:, 0])
        else:
            last = np.array([math.cos(heading), math.sin(heading)])
            self.headings = np.zeros(0)
        self.last_dir = last
        self.heading0 = heading
        self._pts = [tuple(p) for p in self.pts.tolist()]
        self._seg_len = self.seg_len.tolist()
        self._cum = self.cum.tolist()
        self._headings = self.headings.tolist()
        self._last_dir = tuple(np.asarray(last, dtype=float).tolist())

    def at(self, t: float) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad]) at time t [s]."""
        # plain floats (the same arithmetic as numpy's on these arrays, without its
        # per-call cost): Simulation.step asks for every vessel at every step
        s = self.speed * max(t, 0.0)
        pts = self._pts
        if not self._seg_len:
            dx, dy = self._last_dir
            return pts[0][0] + dx * s, pts[0][1] + dy * s, self.heading0
        cum = self._cum
        if s >= cum[-1]:
            extra = s - cum[-1]
            dx, dy = self._last_dir
            return pts[-1][0] + dx * extra, pts[-1][1] + dy * extra, self._headings[-1]
        k = bisect.bisect_right(cum, s) - 1
        f = (s - cum[k]) / self._seg_len[k]
        (x0, y0), (x1, y1) = pts[k], pts[k + 1]
        return x0 + f * (x1 - x0), y0 + f * (y1 - y0), self._headings[k]


class Traffic:
    """Moving vessels of a scenario (``scenario.vessels``), evaluated at any time t [s]."""

    def __init__(self, vessels: Sequence, *, sigma_pos: float = 0.0, sigma_vel: float = 0.0,
                 rng: np.random.Generator | None = None):
        if not (math.isfinite(sigma_pos) and sigma_pos >= 0):
            raise ValueError(f'sigma_pos = {sigma_pos!r}: must be a finite number >= 0 [m]')
        if not (math.isfinite(sigma_vel) and sigma_vel >= 0):
            raise ValueError(f'sigma_vel = {sigma_vel!r}: must be a finite number >= 0 [m/s]')
        if (sigma_pos > 0 or sigma_vel > 0) and rng is None:
            raise ValueError('tracker noise needs a seeded numpy Generator: pass rng=')
        self.vessels = tuple(vessels)
        self.sigma_pos = float(sigma_pos)
        self.sigma_vel = float(sigma_vel)
        self.rng = rng
        self._routes = [_Route(v.x, v.y, v.heading, v.speed, v.route) for v in self.vessels]
        self.ids = np.array([v.id for v in self.vessels], dtype=np.int64)

    def __len__(self) -> int:
        return len(self.vessels)

    def states(self, t: float) -> np.ndarray:
        """True states at t [s], shape (n, 9), columns :data:`TRACK_COLUMNS`."""
        rows = []
        for v, route in zip(self.vessels, self._routes):
            x, y, hdg = route.at(t)
            rows.append((v.id, x, y, v.speed * math.cos(hdg), v.speed * math.sin(hdg), hdg,
                         v.speed, v.length, v.beam))
        return np.array(rows, dtype=float).reshape(-1, len(TRACK_COLUMNS))

    def tracks(self, t: float) -> np.ndarray:
        """What a tracker publishes at t [s]: :meth:`states` with Gaussian noise on x, y
        (sigma_pos) and vx, vy (sigma_vel); heading and speed follow the noisy velocity."""
        out = self.states(t)
        if self.rng is not None and len(out):
            n = len(out)
            if self.sigma_pos > 0:
                out[:, 1:3] += self.rng.normal(0.0, self.sigma_pos, (n, 2))
            if self.sigma_vel > 0:
                out[:, 3:5] += self.rng.normal(0.0, self.sigma_vel, (n, 2))
                out[:, 5] = np.arctan2(out[:, 4], out[:, 3])
                out[:, 6] = np.hypot(out[:, 3], out[:, 4])
        return out
