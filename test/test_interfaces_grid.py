"""The contract's grid value (usv_interfaces_py.grid) and the track columns
(usv_interfaces_py.tracks)."""

from __future__ import annotations

import numpy as np
import pytest

from usv_interfaces_py.grid import Grid, grid_size, nearest_mode
from usv_interfaces_py.tracks import (TRACK_FIELDS, TRACK_FROM_STATE, VESSEL_STATE_FIELDS, Track,
                                      VesselState, tracks_from_states)

GRID = Grid((0.0, 3000.0, 500.0, 2500.0), 100.0)


def test_sizes():
    assert (GRID.nx, GRID.ny) == (31, 21) == grid_size(GRID.bounds, 100.0)
    assert Grid((0.0, 299.999999999, 0.0, 0.0), 100.0).nx == 4  # float bounds: 1e-9 slack


@pytest.mark.parametrize('x, y, cell', [
    (0.0, 500.0, (0, 0)), (149.0, 551.0, (1, 1)), (150.0, 650.0, (2, 2)),  # half to even
    (250.0, 500.0, (2, 0)), (-1e6, 1e6, (0, 20)), (1e6, -1e6, (30, 0)), (3000.0, 2500.0, (30, 20))])
def test_node_of_a_point(x, y, cell):
    assert GRID.cell_of(x, y) == cell
    assert GRID.node_of(x, y) == cell[0] * GRID.ny + cell[1]
    ix, iy = GRID.cells_of([x], [y])
    assert (int(ix[0]), int(iy[0])) == cell
    assert GRID.snap(x, y) == (cell[0] * 100.0, 500.0 + cell[1] * 100.0)


def test_point_of_a_node_round_trips():
    nodes = np.arange(GRID.nx * GRID.ny)
    x, y = GRID.point_of(nodes)
    assert [GRID.node_of(a, b) for a, b in zip(x, y)] == list(nodes)
    assert GRID.point_of(GRID.node_of(1234.0, 1234.0)) == (1200.0, 1200.0)


@pytest.mark.parametrize('bounds, res, name', [
    ((0.0, 1.0, 0.0, 1.0), 0.0, 'resolution'), ((0.0, 1.0, 0.0, 1.0), float('nan'), 'resolution'),
    ((1.0, 0.0, 0.0, 1.0), 1.0, 'bounds'), ((0.0, float('inf'), 0.0, 1.0), 1.0, 'bounds')])
def test_bad_grid_named(bounds, res, name):
    with pytest.raises(ValueError, match=name):
        Grid(bounds, res)


def test_nearest_mode():
    speeds = (0.0, 1.5, 3.0, 5.0)
    assert nearest_mode(speeds, 1.4) == 1 and isinstance(nearest_mode(speeds, 1.4), int)
    assert nearest_mode(speeds, 0.75) == 0  # a tie: the first mode
    assert list(nearest_mode(speeds, [9.0, -1.0, 2.9, 4.0])) == [3, 0, 2, 2]


def test_track_columns():
    assert TRACK_FIELDS == ('x', 'y', 'vx', 'vy', 'length', 'beam', 'id')
    assert VESSEL_STATE_FIELDS == ('id', 'x', 'y', 'vx', 'vy', 'heading', 'speed', 'length',
                                   'beam')
    assert TRACK_FROM_STATE == (1, 2, 3, 4, 7, 8, 0)
    states = np.arange(18.0).reshape(2, 9)
    tracks = tracks_from_states(states)
    for c in Track:
        assert np.array_equal(tracks[:, c], states[:, VesselState[c.name]])
    assert tracks_from_states(np.zeros((0, 9))).shape == (0, 7)
