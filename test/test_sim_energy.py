"""Drive energy against eq. 4-9, and the planner's speed-mode estimate against the sim."""

import math

import numpy as np
import pytest

from usv_sim.cybership2 import NMAX, ActuatorCommand, CyberShip2
from usv_sim.energy import speed_mode_energy, steady_power_W, steady_propeller_speed
from usv_sim.motor import MotorEnergy, motor_constants
from usv_interfaces_py.vessel import load_vessel_params

P = load_vessel_params()


def _manoeuvre(ship):
    cmds = np.zeros((4000, 5))
    cmds[:, 0] = cmds[:, 1] = 3.0
    cmds[1500:, 2] = cmds[1500:, 3] = 0.3
    cmds[2500:, 0] = 1.0
    cmds[3200:, 0] = cmds[3200:, 1] = -2.0
    ship.run(len(cmds), 0.05, cmds)


def test_electrical_energy_is_sum_of_motor_terms_and_shaft_share():
    ship = CyberShip2(P, log_capacity=10_000)
    _manoeuvre(ship)
    e = ship.energy
    assert e['electrical_J'] == pytest.approx(e['copper_J'] + e['electromotive_J']
                                              + e['payload_J'], rel=1e-12)
    assert e['payload_J'] == pytest.approx(P.payload_power_W * ship.time, rel=1e-9)
    # independent check: integrate the logged instantaneous power (trapezoid)
    log = ship.log
    t = np.concatenate([[0.0], log[:, 0]])
    p0 = steady_power_W(P, 0.0)
    power = np.concatenate([[p0], log[:, 12]])
    assert np.trapezoid(power, t) == pytest.approx(e['electrical_J'], rel=0.01)


def test_propulsion_share_equals_shaft_torque_times_speed():
    """Replay the run step by step, integrating Q omega from the drive outputs (eq. 9)."""
    ship = CyberShip2(P, log_capacity=0)
    motor = MotorEnergy(motor_constants(P))
    cmds = np.zeros((4000, 5))
    cmds[:, 0] = cmds[:, 1] = 3.0
    cmds[1500:, 2] = cmds[1500:, 3] = 0.3
    for c in cmds:
        d0 = ship.drive()
        ship.step(0.05, c)
        d1 = ship.drive()
        q = 0.5 * (d0['torque_Nm'] + d1['torque_Nm'])
        w = 0.5 * (d0['omega_rad_s'] + d1['omega_rad_s'])
        motor.add(0.05, q, w)
    e = ship.energy
    assert e['shaft_J'] == pytest.approx(motor.mechanical_J, rel=0.01)
    # Ke = Kt in SI: the electromotive term is exactly the shaft power
    assert e['electromotive_J'] == pytest.approx(e['shaft_J'], rel=1e-12)
    assert e['electromotive_J'] + e['copper_J'] == pytest.approx(
        motor.electromotive_J + motor.copper_J, rel=0.01)


def test_speed_mode_energy_shape_and_order():
    power, accel = speed_mode_energy(P)
    assert power.shape == (4,) and accel.shape == (4, 4)
    assert np.all(np.diff(power) > 0)
    assert power[0] == pytest.approx(P.payload_power_W)
    assert accel[0, 2] > accel[1, 2] > 0
    assert np.all(np.tril(accel) == 0)
    assert speed_mode_energy(P)[0] is power  # cached


def _speed_up(u0, u1):
    """Integrate CyberShip II at full propeller from steady u0 until u1: energy, distance."""
    ship = CyberShip2(P, log_capacity=0)
    n0 = steady_propeller_speed(P, u0)
    ship.set_state((0.0, 0.0, 0.0), (u0, 0.0, 0.0), (n0, n0, 0.0, 0.0, 0.0))
    full = ActuatorCommand.straight(ship.coeffs[NMAX]).as_array()
    while ship.nu[0] < u1:
        ship.run(1, 0.01, full)
    return ship.energy['electrical_J'], math.hypot(*ship.eta[:2])


def test_acceleration_energy_is_monotone_in_the_target_speed():
    """#10 item 1: speeding up to a faster mode never costs less (it did: 0 -> 7.5 m/s was
    charged 0.37 GJ against 0.65 GJ for 0 -> 5 m/s)."""
    _, accel = speed_mode_energy(P)
    for i in range(4):
        row = accel[i, i + 1:]
        assert np.all(np.diff(row) > 0), (i, row)
    for j in range(1, 4):
        col = accel[:j, j]
        assert np.all(np.diff(col) < 0), (j, col)


@pytest.mark.parametrize('u0,u1', [(0.0, 7.5), (2.5, 5.0), (2.5, 7.5), (5.0, 7.5)])
def test_planner_charge_over_a_speed_up_is_what_the_hull_spends(u0, u1):
    """The planner charges power_W[j] per second at mode j plus accel_J[i, j]; over the
    distance a speed-up covers (one straight run at full propeller) that must be the
    electrical energy the dynamics integrate (independently here, at a 5x finer step)."""
    power, accel = speed_mode_energy(P)
    i, j = (0.0, 2.5, 5.0, 7.5).index(u0), (0.0, 2.5, 5.0, 7.5).index(u1)
    e_sim, dist = _speed_up(u0, u1)
    charged = accel[i, j] + power[j] * dist / u1
    assert charged == pytest.approx(e_sim, rel=0.01)


def test_planned_energy_within_10_percent_of_the_flown_path():
    """A straight plan with six speed changes, flown by the simulator (LOS guidance, speed
    keeping, CyberShip II): the planner's energy is within 10 % of the simulator's integral
    (with the old acceleration table it was 16.5 % short)."""
    from dataclasses import replace
    from usv_interfaces_py.scenario import SPEED_MODES, load_scenario
    from usv_planner.cost import energy_J
    from usv_sim.simulation import Simulation
    rows, t, x = [(0.0, 0.0, 0.0, 0.0, 2.5)], 0.0, 0.0
    for speed, dist in [(7.5, 600), (2.5, 400)] * 3:
        for _ in range(dist // 100):
            t, x = t + 100 / speed, x + 100.0
            rows.append((t, x, 0.0, 0.0, speed))
    rows = np.array(rows)
    sc = load_scenario('config/workspace1.yaml')
    sc = replace(sc, start=(0.0, 0.0, 0.0, 2.5), goal=(x, 0.0), vessels=(),
                 static_obstacles=np.zeros((0, 3)), bounds=(-1000.0, x + 1000.0, -2000.0, 2000.0))
    sim = Simulation(sc, P)
    sim.set_plan(rows)
    sim.run(2 * t)
    assert sim.summary()['reached_goal']
    power, accel = speed_mode_energy(P)
    planned = energy_J(rows, power, accel, SPEED_MODES)
    assert planned == pytest.approx(sim.energy_J, rel=0.10)


def test_steady_power_matches_dynamic_sim_at_5_mps():
    n = steady_propeller_speed(P, 5.0)
    ship = CyberShip2(P, log_capacity=0)
    ship.run(int(600 / 0.05), 0.05, ActuatorCommand.straight(n))
    assert ship.nu[0] == pytest.approx(5.0, rel=1e-3)
    assert ship.power_W == pytest.approx(steady_power_W(P, 5.0), rel=0.02)


def test_energy_model_refuses_unreachable_speed():
    with pytest.raises(ValueError, match='n_max'):
        steady_propeller_speed(P, 9.0)


def test_motor_equations():
    m = motor_constants(P)
    me = MotorEnergy(m)
    q, w = 8.0e5, 20.0
    power = me.add(2.0, np.array([q]), np.array([w]))
    i = q / m.gear / m.Kt
    v = m.Ra * i + m.Ke * w * m.gear
    assert power == pytest.approx(v * i + m.P_b, rel=1e-12)
    assert me.mechanical_J == pytest.approx(2.0 * q * w)
    assert me.copper_J == pytest.approx(2.0 * m.Ra * i * i)
    assert math.isclose(me.electrical_J, me.copper_J + me.electromotive_J + me.payload_J)
