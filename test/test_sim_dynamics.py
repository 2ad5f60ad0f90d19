"""CyberShip II dynamics against its equations: speed balance, Froude scaling, turning, rest."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from usv_sim.cybership2 import ActuatorCommand, CyberShip2
from usv_interfaces_py.vessel import load_vessel_params

P = load_vessel_params()


def _settle(scale, n, t_full=400.0, dt_full=0.05, delta=0.0):
    ship = CyberShip2(P, scale=scale, log_capacity=0)
    k = math.sqrt(scale / P.scale_lambda)
    ship.run(int(t_full / dt_full), dt_full * k, ActuatorCommand.straight(n, delta))
    return ship


def test_surge_balance_at_fixed_propeller_speed():
    """u settles where 2 (T_nn n^2 - T_nu n u) = (-X_u - X_|u|u |u| - X_uuu u^2) u."""
    n = 20.0  # rev/s, model scale
    ship = _settle(1.0, n)
    u = ship.nu[0]
    thrust = 2 * (P.T_nn_fwd * n * n - P.T_nu_fwd * n * u)
    drag = (-P.X_u - P.X_uu * abs(u) - P.X_uuu * u * u) * u
    assert thrust == pytest.approx(drag, rel=1e-6)


def test_top_speed_model_and_full_scale():
    u_model = _settle(1.0, P.n_max).nu[0]
    u_full = _settle(70.0, P.n_max / math.sqrt(70.0)).nu[0]
    # the model's top speed is the root of the surge balance at full propeller speed: two
    # propellers' thrust (SPEC §6) against the surge damping (SPEC §6 cites it as 1.009 m/s)
    def f(u):
        return 2 * (P.T_nn_fwd * P.n_max ** 2 - P.T_nu_fwd * P.n_max * u) - (
            -P.X_u * u - P.X_uu * u * u - P.X_uuu * u ** 3)

    assert u_model == pytest.approx(brentq(f, 0, 2), rel=1e-6)
    # Froude scaling (SPEC §6): speed x sqrt(lambda) at the prototype
    assert u_full == pytest.approx(u_model * math.sqrt(70.0), rel=1e-3)


def test_froude_scaling_model_vs_full_scale():
    lam = 70.0
    s = math.sqrt(lam)
    cmds = np.zeros((600, 5))
    cmds[:, 0] = cmds[:, 1] = 25.0
    cmds[200:, 2] = cmds[200:, 3] = 0.4
    cmds[400:, 4] = 20.0
    model = CyberShip2(P, scale=1.0, log_capacity=0, nu=(0.3, 0.0, 0.0))
    full = CyberShip2(P, scale=lam, log_capacity=0, nu=(0.3 * s, 0.0, 0.0))
    model.run(600, 0.02, cmds)
    cf = cmds.copy()
    cf[:, [0, 1, 4]] /= s
    full.run(600, 0.02 * s, cf)
    np.testing.assert_allclose(full.eta[:2], model.eta[:2] * lam, rtol=1e-9, atol=1e-9)
    assert full.eta[2] == pytest.approx(model.eta[2], abs=1e-9)
    np.testing.assert_allclose(full.nu, model.nu * np.array([s, s, 1 / s]), rtol=1e-9,
                               atol=1e-12)
    assert full.energy['electrical_J'] == pytest.approx(
        model.energy['electrical_J'] * lam ** 4, rel=1e-9)  # power x lam^3.5, time x lam^0.5


def test_constant_rudder_gives_steady_turning_circle():
    ship = CyberShip2(P, log_capacity=100_000)
    ship.run(int(600 / 0.05), 0.05, ActuatorCommand.straight(3.0, math.radians(20)))
    log = ship.log
    radii = []
    for t0 in (300.0, 450.0):  # radius from speed over ground / yaw rate, late in the run
        row = log[np.searchsorted(log[:, 0], t0)]
        radii.append(math.hypot(row[4], row[5]) / abs(row[6]))
    assert radii[1] == pytest.approx(radii[0], rel=0.01)
    assert log[-1, 6] > 0  # positive rudder turns to port (CCW)


def test_zero_input_brings_vessel_to_rest_without_drift():
    ship = CyberShip2(P, log_capacity=0, nu=(5.0, 0.0, 0.0))
    ship.run(int(3000 / 0.05), 0.05, ActuatorCommand())
    assert np.all(np.abs(ship.nu) < 5e-3)
    assert abs(ship.eta[1]) < 1e-9 and abs(ship.eta[2]) < 1e-12  # no sideways drift
    x = ship.eta[0]
    ship.run(int(600 / 0.05), 0.05, ActuatorCommand())
    assert ship.eta[0] - x < 5.0


def test_actuator_limits_and_rates():
    ship = CyberShip2(P, log_capacity=100)
    ship.run(20, 0.05, ActuatorCommand(100.0, -100.0, 1.0, -1.0, 100.0))
    a = ship.log[:, 7:12]
    lam = P.scale_lambda
    assert a[0, 0] == pytest.approx(P.n_rate_max / lam * 0.05)
    assert a[0, 2] == pytest.approx(math.radians(P.delta_rate_deg_s) / math.sqrt(lam) * 0.05)
    ship.run(4000, 0.05, ActuatorCommand(100.0, -100.0, 1.0, -1.0, 100.0))
    assert ship.actuators[0] == pytest.approx(P.n_max / math.sqrt(lam))
    assert ship.actuators[1] == pytest.approx(P.n_min / math.sqrt(lam))
    assert ship.actuators[2] == pytest.approx(math.radians(35.0))


def test_rejects_bad_input():
    ship = CyberShip2(P)
    with pytest.raises(ValueError, match='command'):
        ship.step(0.05, [1.0, float('nan'), 0, 0, 0])
    with pytest.raises(ValueError, match='dt'):
        ship.step(-1.0, ActuatorCommand())
