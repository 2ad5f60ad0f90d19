"""The planning grid as a value: node of a point, point of a node, nearest speed mode
(ROS-free; SPEC §5 "Grid and moves").

Node ``(ix, iy)`` sits at ``(x_min + ix * res, y_min + iy * res)`` and has the flat index
``ix * ny + iy``; a point's node is the nearest one (rounded half to even, as numpy and
Python round), clipped into the grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ['Grid', 'grid_size', 'nearest_mode']


def grid_size(bounds: tuple[float, float, float, float], res: float) -> tuple[int, int]:
    """Grid nodes (nx, ny) over ``bounds`` (x_min, x_max, y_min, y_max) [m] at ``res`` [m]."""
    x_min, x_max, y_min, y_max = bounds
    return (int(math.floor((x_max - x_min) / res + 1e-9)) + 1,
            int(math.floor((y_max - y_min) / res + 1e-9)) + 1)


@dataclass(frozen=True)
class Grid:
    """The grid over ``bounds`` (x_min, x_max, y_min, y_max) [m] at ``resolution`` [m]."""

    bounds: tuple[float, float, float, float]
    resolution: float
    nx: int = field(init=False)
    ny: int = field(init=False)

    def __post_init__(self) -> None:
        res = self.resolution
        if not (math.isfinite(res) and res > 0):
            raise ValueError(f'resolution = {res!r}: must be a finite number > 0 [m]')
        b = tuple(float(v) for v in self.bounds)
        if len(b) != 4 or not all(math.isfinite(v) for v in b) or b[1] < b[0] or b[3] < b[2]:
            raise ValueError(f'bounds = {self.bounds!r}: must be finite (x_min, x_max, y_min, '
                             'y_max) with x_min <= x_max and y_min <= y_max [m]')
        object.__setattr__(self, 'bounds', b)
        nx, ny = grid_size(b, res)  # type: ignore[arg-type]
        object.__setattr__(self, 'nx', nx)
        object.__setattr__(self, 'ny', ny)

    @classmethod
    def of(cls, scenario: Any) -> Grid:
        """The grid of a scenario (anything with ``bounds`` and ``grid_resolution``)."""
        return cls(tuple(scenario.bounds), float(scenario.grid_resolution))

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """``(ix, iy)`` of the node nearest ``(x, y)`` [m], clipped into the grid."""
        res, (x_min, _, y_min, _) = self.resolution, self.bounds
        return (min(max(round((x - x_min) / res), 0), self.nx - 1),
                min(max(round((y - y_min) / res), 0), self.ny - 1))

    def node_of(self, x: float, y: float) -> int:
        """Flat index of the node nearest ``(x, y)`` [m], clipped into the grid."""
        ix, iy = self.cell_of(x, y)
        return ix * self.ny + iy

    def cells_of(self, x: npt.ArrayLike,
                 y: npt.ArrayLike) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """:meth:`cell_of` of arrays of points."""
        res, (x_min, _, y_min, _) = self.resolution, self.bounds
        ix = np.clip(np.round((np.asarray(x, dtype=np.float64) - x_min) / res), 0, self.nx - 1)
        iy = np.clip(np.round((np.asarray(y, dtype=np.float64) - y_min) / res), 0, self.ny - 1)
        return ix.astype(np.int64), iy.astype(np.int64)

    def point_of(self, node: npt.ArrayLike) -> tuple[Any, Any]:
        """``(x, y)`` [m] of a flat node index (or an array of them)."""
        n = np.asarray(node)
        res, (x_min, _, y_min, _) = self.resolution, self.bounds
        return x_min + (n // self.ny) * res, y_min + (n % self.ny) * res

    def snap(self, x: float, y: float) -> tuple[float, float]:
        """The point [m] of the node nearest ``(x, y)``."""
        ix, iy = self.cell_of(x, y)
        res, (x_min, _, y_min, _) = self.resolution, self.bounds
        return x_min + ix * res, y_min + iy * res


def nearest_mode(speeds: npt.ArrayLike, speed: npt.ArrayLike) -> Any:
    """Index of the speed mode (of ``speeds`` [m/s]) nearest ``speed`` [m/s]: an int for a
    number, an int64 array for an array (the first mode on a tie)."""
    sp = np.asarray(speeds, dtype=np.float64).reshape(-1)
    v = np.asarray(speed, dtype=np.float64)
    idx = np.argmin(np.abs(v[..., None] - sp), axis=-1)
    return int(idx) if idx.ndim == 0 else idx.astype(np.int64)
