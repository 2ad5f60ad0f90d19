"""The scenario's moving vessels: constant velocity or along a route, with tracker noise.

Each vessel starts at (x, y) [m] with heading [rad, ENU] and speed [m/s]. Without a route it
keeps its velocity; with a route it sails at its speed through the route's waypoints in
order and then keeps the last leg's velocity. :meth:`Traffic.tracks` returns what a tracker
would publish: positions and velocities with optional Gaussian noise (sigma_pos [m],
sigma_vel [m/s]) from a seeded :class:`numpy.random.Generator` passed in.
"""

from __future__ import annotations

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

    def at(self, t: float) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad]) at time t [s]."""
        s = self.speed * max(t, 0.0)
        if len(self.seg_len) == 0:
            d = self.last_dir
            return self.pts[0, 0] + d[0] * s, self.pts[0, 1] + d[1] * s, self.heading0
        if s >= self.cum[-1]:
            extra = s - self.cum[-1]
            p = self.pts[-1] + self.last_dir * extra
            return p[0], p[1], float(self.headings[-1])
        k = int(np.searchsorted(self.cum, s, side='right') - 1)
        f = (s - self.cum[k]) / self.seg_len[k]
        p = self.pts[k] + f * (self.pts[k + 1] - self.pts[k])
        return p[0], p[1], float(self.headings[k])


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
        out = np.empty((len(self.vessels), len(TRACK_COLUMNS)))
        for i, (v, route) in enumerate(zip(self.vessels, self._routes)):
            x, y, hdg = route.at(t)
            out[i] = (v.id, x, y, v.speed * math.cos(hdg), v.speed * math.sin(hdg), hdg,
                      v.speed, v.length, v.beam)
        return out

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
