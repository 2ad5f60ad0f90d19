"""What the planner node accepts from the wire (ROS-free): each check returns ``None`` for an
input that can be used whole, or a one-line reason to refuse it whole (fail closed).

The planner never plans on part of a message: a tracks or static-obstacle message with one
unreadable or impossible row is refused as a whole and the last valid set for that topic is
kept (:class:`usv_planner.schedule.ReplanSchedule`). The bounds below are physical limits,
not tuning: a value beyond them cannot come from a real ship or chart.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py.topics import MAP_FRAME
from usv_interfaces_py.tracks import TRACK_FIELDS, Track

__all__ = ['MAX_SPEED_MPS', 'MAX_YAW_RATE_RPS', 'MAX_LENGTH_M', 'MAX_BEAM_M', 'MIN_LENGTH_M',
           'MIN_BEAM_M', 'MAX_TRACK_ID', 'MAX_RADIUS_M',
           'MAX_COORD_M', 'check_odom', 'check_tracks', 'check_static', 'check_goal']

#: fastest a surface vessel can go [m/s] (58 kn; the fastest ferries make 40 kn)
MAX_SPEED_MPS = 30.0
#: fastest a ship can turn [rad/s] (CyberShip II at 1:70 turns at under 0.1 rad/s)
MAX_YAW_RATE_RPS = 2.0
#: longest ship afloat is 458 m; beam at most 100 m
MAX_LENGTH_M = 500.0
MAX_BEAM_M = 100.0
#: smallest hull a tracker reports [m] (a kayak is 3 m by 0.6 m; CyberShip II, the 1:70
#: model, 1.255 m by 0.29 m); below it a length is not a hull but bytes read in the wrong
#: order (a flipped ``is_bigendian`` turns 88.0 into 6e-41)
MIN_LENGTH_M = 0.5
MIN_BEAM_M = 0.1
#: track ids are whole numbers a FLOAT32 holds exactly
MAX_TRACK_ID = 2 ** 24
#: largest island one obstacle point may stand for [m]
MAX_RADIUS_M = 50_000.0
#: farthest a coordinate in ``map`` may be from its origin [m] (a local ENU frame)
MAX_COORD_M = 1.0e7

_TRACK_COLS = TRACK_FIELDS
_STATIC_COLS = ('x', 'y', 'radius')


def _first_non_finite(rows: np.ndarray, cols: tuple[str, ...]) -> str | None:
    bad = ~np.isfinite(rows)
    if not bad.any():
        return None
    i, j = (int(v) for v in np.argwhere(bad)[0])
    return f'row {i} {cols[j]} = {float(rows[i, j])!r}: must be finite'


def _first_beyond(values: np.ndarray, lo: float, hi: float, what: str, unit: str,
                  *, lo_open: bool = False) -> str | None:
    low = values <= lo if lo_open else values < lo
    bad = np.nonzero(low | (values > hi))[0]
    if not len(bad):
        return None
    i = int(bad[0])
    bracket = '(' if lo_open else '['
    return f'row {i} {what} = {values[i]:.6g} {unit}: must be in {bracket}{lo:g}, {hi:g}] {unit}'


def check_odom(state: np.ndarray) -> str | None:
    """State ``[x, y, yaw, u, v, r]``: finite, in the map's range, at a ship's speed."""
    names = ('x', 'y', 'yaw', 'u', 'v', 'r')
    for name, value in zip(names, state):
        if not math.isfinite(value):
            return f'{name} = {float(value)!r}: must be finite'
    if max(abs(state[0]), abs(state[1])) > MAX_COORD_M:
        return f'position ({state[0]:.6g}, {state[1]:.6g}) m is beyond {MAX_COORD_M:g} m'
    speed = math.hypot(state[3], state[4])
    if speed > MAX_SPEED_MPS:
        return f'speed {speed:.6g} m/s is beyond {MAX_SPEED_MPS:g} m/s'
    if abs(state[5]) > MAX_YAW_RATE_RPS:
        return f'yaw rate {state[5]:.6g} rad/s is beyond {MAX_YAW_RATE_RPS:g} rad/s'
    return None


def _check_rows(rows: np.ndarray, cols: tuple[str, ...]) -> str | None:
    """Every row finite, every position within :data:`MAX_COORD_M`."""
    why = _first_non_finite(rows, cols)
    if why:
        return why
    far = np.nonzero(np.abs(rows[:, :2]).max(axis=1) > MAX_COORD_M)[0]
    if len(far):
        i = int(far[0])
        return f'row {i} position ({rows[i, 0]:.6g}, {rows[i, 1]:.6g}) m is beyond ' \
               f'{MAX_COORD_M:g} m'
    return None


def check_tracks(tracks: np.ndarray) -> str | None:
    """Tracks ``(n, 7)`` ``[x, y, vx, vy, length, beam, id]``: every row finite and real (a
    hull of a real size, a whole-number id)."""
    if len(tracks) == 0:
        return None
    speed = np.hypot(tracks[:, Track.VX], tracks[:, Track.VY])
    return (_check_rows(tracks, _TRACK_COLS)
            or _first_beyond(speed, 0.0, MAX_SPEED_MPS, 'speed', 'm/s')
            or _first_beyond(tracks[:, Track.LENGTH], MIN_LENGTH_M, MAX_LENGTH_M, 'length', 'm')
            or _first_beyond(tracks[:, Track.BEAM], MIN_BEAM_M, MAX_BEAM_M, 'beam', 'm')
            or _first_bad_id(tracks[:, Track.ID]))


def _first_bad_id(ids: np.ndarray) -> str | None:
    bad = np.nonzero((ids != np.round(ids)) | (ids < 0) | (ids > MAX_TRACK_ID))[0]
    if not len(bad):
        return None
    i = int(bad[0])
    return f'row {i} id = {ids[i]:.6g}: must be a whole number in [0, {MAX_TRACK_ID}]'



def check_static(static: np.ndarray) -> str | None:
    """Static obstacles ``(n, 3)`` ``[x, y, radius]``: every row finite, radius > 0."""
    if len(static) == 0:
        return None
    return (_check_rows(static, _STATIC_COLS)
            or _first_beyond(static[:, 2], 0.0, MAX_RADIUS_M, 'radius', 'm', lo_open=True))


def check_goal(frame_id: str, goal: tuple[float, float],
               bounds: tuple[float, float, float, float]) -> str | None:
    """A goal pose: in ``map`` (no TF here), finite, inside the scenario's bounds."""
    if frame_id != MAP_FRAME:
        return (f"frame_id {frame_id!r}: must be '{MAP_FRAME}' (the planner has no TF to "
                'transform it)')
    x, y = goal
    if not (math.isfinite(x) and math.isfinite(y)):
        return f'({float(x)!r}, {float(y)!r}): must be finite'
    x0, x1, y0, y1 = bounds
    if not (x0 <= x <= x1 and y0 <= y <= y1):
        return f'({x:.6g}, {y:.6g}) m is outside the scenario bounds {[x0, x1, y0, y1]}'
    return None
