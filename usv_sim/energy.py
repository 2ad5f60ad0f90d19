"""The planner's energy estimate per speed mode, from the simulator's own vessel model.

Paper §4.2: L_pow = I V + P_b (eq. 4) with the steady-state DC-motor equations (eq. 6-7), so
L_pow = Ra Q^2/Kt^2 + (Ke/Kt) Q omega + P_b per motor (eq. 9's structure). The shaft torque
Q and speed omega come from CyberShip II's propeller model (:mod:`usv_sim.cybership2`) at
the thrust that holds each speed, and the acceleration energy from integrating that same
model, so the planner's estimate and the simulator's energy integral share one source of
truth (:class:`usv_interfaces_py.vessel.VesselParams`). All values are at Froude scale
``params.scale_lambda`` (full scale) unless ``scale`` is given: speeds [m/s], power [W],
energy [J].
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .cybership2 import CyberShip2, ActuatorCommand, scaled_coefficients
from .cybership2 import (KQ, NMAX, PD, TNNF, TNUF, XU, XUU, XUUU)
from .motor import motor_constants, motor_power
from usv_interfaces_py.vessel import VesselParams

__all__ = ['surge_resistance_N', 'steady_propeller_speed', 'steady_power_W',
           'speed_mode_energy', 'top_speed', 'EnergyModelError']

SPEED_MODES = (0.0, 2.5, 5.0, 7.5)  # [m/s], the paper's stop/decelerate/normal/accelerate


class EnergyModelError(ValueError):
    """A requested speed cannot be held or reached with the vessel's propellers."""


def _coeffs(params: VesselParams, scale: float | None) -> np.ndarray:
    return scaled_coefficients(params, scale)


def surge_resistance_N(params: VesselParams, u: float, scale: float | None = None) -> float:
    """Straight-line surge resistance d11(u) u [N] at surge speed u [m/s] (SPEC §6's D(nu))."""
    c = _coeffs(params, scale)
    return float((-c[XU] - c[XUU] * abs(u) - c[XUUU] * u * u) * u)


def steady_propeller_speed(params: VesselParams, u: float, scale: float | None = None) -> float:
    """Propeller speed n [rev/s] (both propellers) holding surge speed u >= 0 [m/s]:
    2 (T_nn n^2 - T_nu n u) = d11(u) u, solved for n >= 0.

    Raises:
        EnergyModelError: u is negative, not finite, or above the vessel's top speed.
    """
    if not (math.isfinite(u) and u >= 0):
        raise EnergyModelError(f'u = {u!r}: need a finite speed >= 0 [m/s]')
    c = _coeffs(params, scale)
    thrust = 0.5 * surge_resistance_N(params, u, scale)
    b = c[TNUF] * u
    n = (b + math.sqrt(b * b + 4.0 * c[TNNF] * thrust)) / (2.0 * c[TNNF])
    if n > c[NMAX] * (1 + 1e-12):
        raise EnergyModelError(f'u = {u!r} m/s needs n = {n:.4g} rev/s > n_max = '
                               f'{c[NMAX]:.4g} rev/s (top speed {top_speed(params, scale):.4g}'
                               ' m/s)')
    return n


def top_speed(params: VesselParams, scale: float | None = None) -> float:
    """Straight-line speed [m/s] at full propeller speed n_max (bisection on the balance)."""
    c = _coeffs(params, scale)
    n = c[NMAX]
    lo, hi = 0.0, 1.0
    def excess(u):
        return 2 * (c[TNNF] * n * n - c[TNUF] * n * u) - surge_resistance_N(params, u, scale)
    while excess(hi) > 0:
        hi *= 2
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def steady_power_W(params: VesselParams, u: float, scale: float | None = None) -> float:
    """Total electrical power [W] (all motors + P_b) holding surge speed u [m/s] (eq. 4, 9).

    Per propeller: thrust T = d11(u) u / 2, n from :func:`steady_propeller_speed`, shaft
    torque Q = (K_Q/K_T) D T, shaft speed omega = 2 pi n; motor power by eq. 6-7.
    """
    c = _coeffs(params, scale)
    motor = motor_constants(params, scale)
    n = steady_propeller_speed(params, u, scale)
    thrust = 0.5 * surge_resistance_N(params, u, scale)
    q = c[KQ] * c[PD] * thrust
    return motor.n_motors * motor_power(q, 2 * math.pi * n, motor) + motor.P_b


def _accel_energy(params: VesselParams, u0: float, u1: float, scale: float | None,
                  dt: float, t_max: float) -> tuple[float, float, float]:
    """Electrical energy [J], time [s] and distance [m] to accelerate u0 -> u1 [m/s] at full
    propeller (rate-limited from the steady n at u0), integrating CyberShip II in straight
    surge."""
    ship = CyberShip2(params, scale=scale, log_capacity=0)
    n0 = steady_propeller_speed(params, u0, scale)
    ship.set_state((0.0, 0.0, 0.0), (u0, 0.0, 0.0), (n0, n0, 0.0, 0.0, 0.0))
    cmd = ActuatorCommand.straight(ship.coeffs[NMAX]).as_array()
    t_prev, e_prev, u_prev, d_prev = 0.0, 0.0, u0, 0.0
    while ship.time < t_max:
        ship.run(1, dt, cmd)
        u, e = ship.state[3], ship.state[11]
        d = math.hypot(ship.state[0], ship.state[1])
        if u >= u1:
            f = (u1 - u_prev) / (u - u_prev)
            return e_prev + f * (e - e_prev), t_prev + f * dt, d_prev + f * (d - d_prev)
        t_prev, e_prev, u_prev, d_prev = ship.time, e, u, d
    raise EnergyModelError(f'speed {u1!r} m/s not reached from {u0!r} m/s in {t_max} s')


@lru_cache(maxsize=32)
def _speed_mode_energy(params: VesselParams, speeds: tuple[float, ...], scale: float | None,
                       dt: float) -> tuple[np.ndarray, np.ndarray]:
    k = len(speeds)
    power = np.array([steady_power_W(params, s, scale) for s in speeds])
    accel = np.zeros((k, k))
    lam = params.scale_lambda if scale is None else scale
    t_max = 3600.0 * math.sqrt(lam / params.scale_lambda)
    for i in range(k):
        for j in range(k):
            if speeds[j] > speeds[i]:
                e, _t, d = _accel_energy(params, speeds[i], speeds[j], scale, dt, t_max)
                accel[i, j] = max(0.0, e - power[j] * d / speeds[j])
    power.flags.writeable = False
    accel.flags.writeable = False
    return power, accel


def speed_mode_energy(params: VesselParams, speeds=SPEED_MODES, *, scale: float | None = None,
                      dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Steady power per speed mode and acceleration energy between modes.

    Returns ``power_W`` (k,) [W]: total electrical power (both motors + P_b) holding
    ``speeds[k]`` [m/s] in straight surge; ``accel_J`` (k, k) [J]: the electrical energy to
    accelerate from ``speeds[i]`` to ``speeds[j]`` at full (saturated, rate-limited)
    propeller speed beyond what holding ``speeds[j]`` over the distance the speed-up covers
    would cost (``power_W[j] * distance / speeds[j]``), so that a planner charging
    ``power_W[j]`` per step-time plus ``accel_J`` pays what the hull spends on the way; 0
    when j <= i (decelerating costs nothing extra), clamped at 0 below. Cached per (params, speeds,
    scale, dt); the arrays are read-only. ``dt`` [s] defaults to 0.05 s at full scale.
    """
    sp = tuple(float(s) for s in speeds)
    lam = params.scale_lambda if scale is None else float(scale)
    step = 0.05 * math.sqrt(lam / params.scale_lambda) if dt is None else float(dt)
    return _speed_mode_energy(params, sp, None if scale is None else float(scale), step)
