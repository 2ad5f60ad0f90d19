"""usv_sim.manoeuvring: the vessel's steady turn and whether a grid suits it (SPEC §6)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from usv_planner.grid import DIRS
from usv_sim.cybership2 import CyberShip2
from usv_sim.energy import steady_propeller_speed
from usv_sim.manoeuvring import (GRID16_DIRECTIONS, GRID16_RADIUS_FACTOR, check_grid_suits_vessel,
                                 grid16_radius_factor, grid_turn_radius, steady_turn_radius)
from usv_interfaces_py.vessel import load_vessel_params

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'cybership2.yaml'


@pytest.fixture(scope='module')
def params():
    return load_vessel_params(CONFIG)


def test_direction_set_is_the_planners():
    assert GRID16_DIRECTIONS.tolist() == DIRS.tolist()


def test_grid16_factor_is_axis_to_knight():
    assert GRID16_RADIUS_FACTOR == pytest.approx(1.0 / math.atan(0.5), rel=1e-12)
    assert GRID16_RADIUS_FACTOR == pytest.approx(2.157, abs=1e-3)
    # an 8-grid turns 45 deg per unit step: 1 / (pi/4) cells
    eight = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]
    assert grid16_radius_factor(np.array(eight)) == pytest.approx(4 / math.pi)
    assert grid_turn_radius(100.0) == pytest.approx(100.0 * GRID16_RADIUS_FACTOR)


def test_spec_radius_at_cruise(params):
    # SPEC §6: "the ship turns on a >= 106 m radius at full rudder"
    r = steady_turn_radius(params, 5.0)
    assert 100.0 < r < 115.0


def test_radius_is_the_simulated_circle(params):
    """Independent check: the late positions of the same manoeuvre lie on a circle of that
    radius (fit by the distance to the centroid of one full revolution)."""
    speed = 5.0
    r_fit = steady_turn_radius(params, speed)
    n = steady_propeller_speed(params, speed)
    ship = CyberShip2(params)
    ship.set_state((0, 0, 0), (speed, 0, 0), (n, n, 0, 0, 0))
    ship.run(6000, 0.1, np.array([n, n, params.delta_max, params.delta_max, 0.0]))
    log = ship.log
    late = log[log[:, 0] > 300.0]
    yaw = np.unwrap(late[:, 3])
    one_turn = late[yaw - yaw[0] <= 2 * math.pi]
    centre = one_turn[:, 1:3].mean(axis=0)
    dist = np.hypot(*(one_turn[:, 1:3] - centre).T)
    assert dist.std() < 0.01 * dist.mean()
    assert dist.mean() == pytest.approx(r_fit, rel=0.01)


def test_rudder_argument(params):
    full = steady_turn_radius(params, 5.0)
    assert steady_turn_radius(params, 5.0, rudder=-params.delta_max) == full
    # less rudder, wider circle (only a little: the hull is course-unstable, SPEC §7)
    assert steady_turn_radius(params, 5.0, rudder=0.5 * params.delta_max) > 1.02 * full
    with pytest.raises(ValueError, match='rudder'):
        steady_turn_radius(params, 5.0, rudder=0.0)
    with pytest.raises(ValueError, match='rudder'):
        steady_turn_radius(params, 5.0, rudder=2 * params.delta_max)
    with pytest.raises(ValueError, match='speed'):
        steady_turn_radius(params, 0.0)
    with pytest.raises(ValueError):
        steady_turn_radius(params, 50.0)  # beyond the top speed


def test_radius_scales_with_lambda(params):
    """Froude scaling: at the Froude-similar speed (x sqrt(35/70)) lengths scale with lambda."""
    half = dataclasses.replace(params, scale_lambda=0.5 * params.scale_lambda)
    r70 = steady_turn_radius(params, 5.0)
    r35 = steady_turn_radius(half, 5.0 * math.sqrt(0.5))
    assert r35 == pytest.approx(0.5 * r70, rel=0.02)
    # at the same 5 m/s the smaller ship turns tighter still
    assert steady_turn_radius(half, 5.0) < r35


def test_grid_check(params):
    msg = check_grid_suits_vessel(10.0, params)
    assert msg is not None and '\n' not in msg
    assert 'grid_resolution 10 m' in msg and '21.6 m' in msg
    need = 2 * steady_turn_radius(params, 5.0) / GRID16_RADIUS_FACTOR
    assert f'grid_resolution >= {need:.1f} m' in msg
    assert check_grid_suits_vessel(100.0, params) is None
    # the 5 % tolerance, not more
    assert check_grid_suits_vessel(0.96 * need, params) is None
    assert check_grid_suits_vessel(0.94 * need, params) is not None
    # a smaller ship suits a finer grid
    half = dataclasses.replace(params, scale_lambda=35.0)
    assert check_grid_suits_vessel(60.0, half, cruise_speed=5.0 * math.sqrt(0.5)) is None
