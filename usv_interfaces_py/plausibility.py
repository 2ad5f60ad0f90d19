"""Plausibility of inputs (SPEC §4's contract; rclpy-free): rules that judge a message that
reads well against what the receiver already knows -- its own clock, the last accepted
odometry, the frames of the interface, the chart so far.

Each ``check_*`` returns ``None`` for a plausible input, else a one-line reason to refuse it
whole; the planner node applies them (:class:`usv_planner.schedule.ReplanSchedule`) and says
what it refused on ``/diagnostics``. The rules (docs/reliability.md):

* **Time**: a stamp more than ``limit_s`` after the receiver's own clock is from the future
  and refused, before or after the first odometry; nothing moves a stamp mark forward on the
  word of a message alone.
* **Position**: consecutive odometry may not move farther than ``max_speed_mps`` times the
  time between their stamps plus :data:`JUMP_FLOOR_M`; a refused jump is re-anchored only
  when the jumped positions go on agreeing with one another for ``reanchor_s`` (a position
  reset, not a glitch).
* **Frames**: odometry, tracks and static obstacles are in ``map`` like goals (no TF here).
* **Chart**: islands only accumulate (:func:`merge_chart`): an empty ``/obstacles/static``
  adds nothing and erases nothing, so no plan crosses an island the scenario or an earlier
  message charted.
* **Goals**: a goal inside an island's radius plus the USV's safety distance is refused.
* **Bounded work**: a replan plans on at most N vessels, the nearest by time to CPA
  (:func:`nearest_tracks`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .topics import MAP_FRAME

__all__ = ['JUMP_FLOOR_M', 'MAX_CHART_ISLANDS', 'check_frame', 'check_position_jump',
           'check_stamp_ahead', 'goal_in_island', 'merge_chart', 'nearest_tracks',
           'time_to_cpa']

#: a position jump up to this is always plausible [m] (GNSS noise, a filter's correction)
JUMP_FLOOR_M = 50.0
#: most islands a chart may hold (a static publisher that invents islands is refused beyond)
MAX_CHART_ISLANDS = 100_000


def check_stamp_ahead(what: str, stamp_s: float, clock_s: float | None,
                      limit_s: float) -> str | None:
    """``stamp_s`` more than ``limit_s`` after the receiver's clock ``clock_s`` [s] (None:
    no clock, nothing to judge by) is from the future."""
    if clock_s is None or not math.isfinite(clock_s):
        return None
    if not math.isfinite(stamp_s):
        return f'{what} stamp {stamp_s!r} is not finite'
    if stamp_s > clock_s + limit_s:
        return (f'{what} stamped {stamp_s:.6g} s, {stamp_s - clock_s:.6g} s after this node\'s '
                f'clock ({clock_s:.3f} s): from the future (limit {limit_s:g} s)')
    return None


def check_frame(what: str, frame_id: str, expected: str = MAP_FRAME) -> str | None:
    """A message's ``header.frame_id`` must be ``expected`` (there is no TF to move it)."""
    if frame_id != expected:
        return (f'{what} frame_id {frame_id!r}: must be {expected!r} (the planner has no TF '
                'to transform it)')
    return None


def check_position_jump(prev_xy: tuple[float, float], prev_stamp_s: float,
                        xy: tuple[float, float], stamp_s: float, *,
                        max_speed_mps: float) -> str | None:
    """A move from ``prev_xy`` at ``prev_stamp_s`` to ``xy`` at ``stamp_s`` the ship cannot
    make: farther than ``max_speed_mps * dt + JUMP_FLOOR_M``; ``max_speed_mps <= 0`` = off."""
    if max_speed_mps <= 0:
        return None
    dt = abs(stamp_s - prev_stamp_s)
    d = math.hypot(xy[0] - prev_xy[0], xy[1] - prev_xy[1])
    allowed = max_speed_mps * dt + JUMP_FLOOR_M
    if d > allowed:
        return (f'position ({xy[0]:.1f}, {xy[1]:.1f}) m is {d:.1f} m from the last accepted '
                f'({prev_xy[0]:.1f}, {prev_xy[1]:.1f}) m {dt:.3g} s earlier: a ship cannot move '
                f'that far (limit {max_speed_mps:g} m/s x dt + {JUMP_FLOOR_M:g} m = '
                f'{allowed:.1f} m)')
    return None


def goal_in_island(goal: tuple[float, float], islands: npt.ArrayLike,
                   safety_distance_m: float) -> str | None:
    """Why ``goal`` cannot be reached: inside island ``i``'s radius + ``safety_distance_m``
    (eq. 11), or None."""
    obs = np.asarray(islands, dtype=np.float64).reshape(-1, 3)
    if not len(obs):
        return None
    d = np.hypot(obs[:, 0] - goal[0], obs[:, 1] - goal[1]) - obs[:, 2] - safety_distance_m
    inside = np.flatnonzero(d <= 0)
    if not len(inside):
        return None
    i = int(inside[0])
    ox, oy, r = obs[i]
    return (f'({goal[0]:.1f}, {goal[1]:.1f}) m is inside charted island {i} at ({ox:.1f}, '
            f'{oy:.1f}) radius {r:.1f} m (+ safety distance {safety_distance_m:g} m)')


def merge_chart(chart: npt.ArrayLike | None, islands: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The chart ``(n, 3)`` ``[x, y, radius]`` with ``islands`` added (rows it already holds
    are not repeated; the order of first appearance is kept): islands only accumulate."""
    old = np.zeros((0, 3)) if chart is None else np.asarray(chart, dtype=np.float64)
    new = np.asarray(islands, dtype=np.float64).reshape(-1, 3)
    if not len(new):
        return old.reshape(-1, 3)
    both = np.vstack([old.reshape(-1, 3), new])
    _, first = np.unique(both, axis=0, return_index=True)
    return np.ascontiguousarray(both[np.sort(first)])


def time_to_cpa(tracks: npt.ArrayLike, state: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The rank key of each track ``[x, y, vx, vy, ...]`` for a USV at ``state``
    ``[x, y, yaw, u, v, ...]`` [s]: the time to the closest point of approach (>= 0, so 0
    for a vessel drawing away) plus the time the USV needs to cover the CPA distance at its
    speed (at least 1 m/s) -- a vessel that will pass close soon ranks first."""
    rows = np.asarray(tracks, dtype=np.float64).reshape(len(tracks), -1)
    st = np.asarray(state, dtype=np.float64)
    yaw, u, v = float(st[2]), float(st[3]), float(st[4])
    c, s = math.cos(yaw), math.sin(yaw)
    own_v = np.array([u * c - v * s, u * s + v * c])
    p = rows[:, :2] - st[:2]
    w = rows[:, 2:4] - own_v
    ww = np.einsum('ij,ij->i', w, w)
    with np.errstate(divide='ignore', invalid='ignore'):
        t = np.where(ww > 1e-12, -np.einsum('ij,ij->i', p, w) / ww, 0.0)
    t = np.maximum(t, 0.0)
    d_cpa = np.hypot(p[:, 0] + w[:, 0] * t, p[:, 1] + w[:, 1] * t)
    return t + d_cpa / max(math.hypot(u, v), 1.0)


def nearest_tracks(tracks: npt.ArrayLike, state: npt.ArrayLike,
                   max_tracks: int) -> npt.NDArray[np.float64]:
    """At most ``max_tracks`` rows of ``tracks``, the nearest by :func:`time_to_cpa` (ties
    by row order), in their original order; all of them when there are no more."""
    rows = np.asarray(tracks, dtype=np.float64)
    if len(rows) <= max_tracks:
        return rows
    keep = np.sort(np.argsort(time_to_cpa(rows, state), kind='stable')[:max_tracks])
    return rows[keep]
