"""The columns of a vessel track row, named once (ROS-free).

Two layouts, both numpy rows of float64:

* a **track** ``(n, 7)`` :data:`TRACK_FIELDS` ``[x, y, vx, vy, length, beam, id]``: what
  ``/obstacles/tracks`` carries (the ``PointCloud2`` field names) and what the planner
  reads (positions [m], velocity [m/s] in ``map``, hull [m], the tracker's id);
* a **vessel state** ``(n, 9)`` :data:`VESSEL_STATE_FIELDS` ``[id, x, y, vx, vy, heading,
  speed, length, beam]``: the simulator's traffic (true or tracked), heading [rad] and
  speed [m/s] alongside the velocity.

Index a column by its name, e.g. ``tracks[:, Track.VX]``, ``states[:, VesselState.HEADING]``;
:func:`tracks_from_states` turns the second layout into the first.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
import numpy.typing as npt

__all__ = ['TRACK_FIELDS', 'TRACK_FROM_STATE', 'VESSEL_STATE_FIELDS', 'Track', 'VesselState',
           'tracks_from_states']


class Track(IntEnum):
    """Columns of a track row (``/obstacles/tracks``, the planner)."""

    X = 0       # [m]
    Y = 1       # [m]
    VX = 2      # [m/s]
    VY = 3      # [m/s]
    LENGTH = 4  # [m]
    BEAM = 5    # [m]
    ID = 6


class VesselState(IntEnum):
    """Columns of a vessel-state row (the simulator's traffic)."""

    ID = 0
    X = 1        # [m]
    Y = 2        # [m]
    VX = 3       # [m/s]
    VY = 4       # [m/s]
    HEADING = 5  # [rad]
    SPEED = 6    # [m/s]
    LENGTH = 7   # [m]
    BEAM = 8     # [m]


#: the track row's field names, in column order (the ``PointCloud2`` fields)
TRACK_FIELDS: tuple[str, ...] = tuple(c.name.lower() for c in Track)
#: the vessel-state row's field names, in column order
VESSEL_STATE_FIELDS: tuple[str, ...] = tuple(c.name.lower() for c in VesselState)
#: the vessel-state column of each track column
TRACK_FROM_STATE: tuple[int, ...] = tuple(int(VesselState[c.name]) for c in Track)


def tracks_from_states(states: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Vessel states ``(n, 9)`` -> tracks ``(n, 7)`` (a copy)."""
    arr = np.asarray(states, dtype=np.float64).reshape(-1, len(VesselState))
    return arr[:, list(TRACK_FROM_STATE)]
