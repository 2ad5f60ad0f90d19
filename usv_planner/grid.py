"""The 16-connected planning grid (SPEC §5 "Grid and moves").

Directions are the 8 neighbours plus the 8 knight moves, ordered by angle counter-clockwise
from +x, so that the turn limit of the paper (at most about 22.5 degrees per step) reads:
the next direction index is the current one or one of its two angular neighbours
(``(d - 1) % 16``, ``d``, ``(d + 1) % 16``); neighbouring directions are 18.4 or 26.6 degrees
apart.

Node ``(ix, iy)`` sits at ``(x_min + ix * res, y_min + iy * res)`` and has the flat index
``ix * ny + iy``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from usv_interfaces_py.grid import grid_size as grid_size  # re-exported

#: (dx, dy) in cells, ordered by angle CCW from +x.
DIRS = np.array([
    (1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
    (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1),
], dtype=np.int64)
#: Heading of each direction [rad], in (-pi, pi].
DIR_ANGLE = np.arctan2(DIRS[:, 1], DIRS[:, 0]).astype(np.float64)
#: Step length of each direction in cells (1, sqrt(2) or sqrt(5)).
DIR_LEN = np.hypot(DIRS[:, 0], DIRS[:, 1]).astype(np.float64)
N_DIRS = 16

#: Fractions of a step at which a segment is checked against static obstacles.
EDGE_SAMPLES = np.array([0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0])


def nearest_direction(heading: float) -> int:
    """Index of the grid direction closest to ``heading`` [rad]."""
    diff = np.abs(np.angle(np.exp(1j * (DIR_ANGLE - heading))))
    return int(np.argmin(diff))


def are_neighbours(d0: int, d1: int) -> bool:
    """True when ``d1`` obeys the turn limit after ``d0`` (same or angular neighbour)."""
    return (d1 - d0) % N_DIRS in (0, 1, N_DIRS - 1)


def clearance(x: np.ndarray, y: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """Distance [m] from points to the nearest static obstacle's edge (inf with none)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.full(x.shape, np.inf)
    for ox, oy, r in obstacles:
        out = np.minimum(out, np.hypot(x - ox, y - oy) - r)
    return out


def static_masks(bounds, res: float, obstacles: np.ndarray, safety: float):
    """Feasibility of nodes and of the 16 edges out of every node (eq. 11).

    Returns ``(nx, ny, free_node[nx*ny], free_edge[nx*ny, 16], clear[nx*ny])`` where an edge is
    free when its end node is in bounds and every sample along it lies outside
    ``radius + safety`` of every obstacle, and ``clear`` is the clearance of eq. 21's D [m].
    """
    x_min, _, y_min, _ = bounds
    nx, ny = grid_size(bounds, res)
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing='ij')
    ix = ix.ravel()
    iy = iy.ravel()
    px = x_min + ix * res
    py = y_min + iy * res
    clear = clearance(px, py, obstacles)
    free_node = clear > safety
    free_edge = np.zeros((nx * ny, N_DIRS), dtype=np.bool_)
    for d, (dx, dy) in enumerate(DIRS):
        jx = ix + dx
        jy = iy + dy
        free_edge[:, d] = free_node & (jx >= 0) & (jx < nx) & (jy >= 0) & (jy < ny)
    # An edge's samples lie within a knight move (sqrt(5) cells) of its node, so an obstacle
    # can only block the edges of nodes in a box of half-side radius + safety + that reach.
    reach = safety + math.sqrt(5.0) * res + 1e-9
    for ox, oy, r in np.asarray(obstacles, dtype=np.float64).reshape(-1, 3):
        near = np.flatnonzero((np.abs(px - ox) <= r + reach) & (np.abs(py - oy) <= r + reach))
        if near.size == 0:
            continue
        for d, (dx, dy) in enumerate(DIRS):
            ok = free_edge[near, d]
            for f in EDGE_SAMPLES:
                ok &= np.hypot(px[near] + f * dx * res - ox, py[near] + f * dy * res - oy) - r \
                    > safety
            free_edge[near, d] = ok
    return nx, ny, free_node, free_edge, clear


def edge_graph(nx: int, ny: int, free_edge: np.ndarray, res: float):
    """Sparse 16-connected graph of the free edges, weights = step length [m]."""
    src, dst, w = [], [], []
    nodes = np.arange(nx * ny)
    ix, iy = nodes // ny, nodes % ny
    for d, (dx, dy) in enumerate(DIRS):
        m = free_edge[:, d]
        src.append(nodes[m])
        dst.append((ix[m] + dx) * ny + iy[m] + dy)
        w.append(np.full(int(m.sum()), DIR_LEN[d] * res))
    return coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))),
                      shape=(nx * ny, nx * ny)).tocsr()


def geodesic_to(nx: int, ny: int, free_edge: np.ndarray, res: float,
                targets: np.ndarray) -> np.ndarray:
    """Exact shortest 16-connected distance [m] from every node to the nearest of ``targets``
    among the static obstacles, ignoring vessels and the turn limit (scipy's csgraph Dijkstra).

    Its value at the start is the benchmark's lower bound on travel distance.
    """
    graph = edge_graph(nx, ny, free_edge, res)
    return dijkstra(graph.T.tocsr(), directed=True, indices=np.atleast_1d(targets),
                    min_only=True)
