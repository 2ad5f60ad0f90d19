"""DC-motor electrical model of the propulsion drive (paper eq. 4-9, steady-state eq. 6-7).

Per propulsion motor, with shaft torque Q [N m] and shaft speed omega [rad/s] at the
propeller, a reduction gear of ratio g (motor speed / propeller speed, lossless):

    Q_m = Q / g,  omega_m = g omega                       (gear)
    I = Q_m / Kt                                          (eq. 7)
    V = Ra I + Ke omega_m                                 (eq. 6, steady state)
    P = V I = Ra Q_m^2 / Kt^2 + (Ke / Kt) Q_m omega_m     (eq. 9's structure)

and the vessel's electrical load is sum_motors P + P_b (eq. 4). With Ke = Kt in SI units the
electromotive term equals the shaft power Q omega exactly. The kernels here are shared by
the simulator (:mod:`usv_sim.cybership2`) and the planner's estimate (:mod:`usv_sim.energy`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from usv_interfaces_py._jit import njit
from usv_interfaces_py.vessel import VesselParams

__all__ = ['MotorConstants', 'motor_constants', 'motor_power', 'MotorEnergy']


@dataclass(frozen=True)
class MotorConstants:
    """Drive constants at one Froude scale: Ra [ohm], Ke [V s/rad], Kt [N m/A], gear [-],
    n_motors [-], P_b [W]."""

    Ra: float
    Ke: float
    Kt: float
    gear: float
    n_motors: int
    P_b: float

    def as_array(self) -> np.ndarray:
        return np.array([self.Ra, self.Ke, self.Kt, self.gear, float(self.n_motors), self.P_b])


def motor_constants(params: VesselParams, scale: float | None = None) -> MotorConstants:
    """The drive constants at Froude scale ``scale`` (default: ``params.scale_lambda``).

    The YAML constants are for ``params.scale_lambda``. At another scale s = scale /
    scale_lambda the drive is scaled so that every electrical power scales like mechanical
    power (s^3.5): Ke = Kt x s^2.25 (then current and voltage both scale s^1.75), Ra
    unchanged, P_b x s^3.5. This keeps a model-scale run and a full-scale run comparable.
    """
    lam = params.scale_lambda if scale is None else float(scale)
    s = lam / params.scale_lambda
    return MotorConstants(Ra=params.motor_Ra, Ke=params.motor_Ke * s ** 2.25,
                          Kt=params.motor_Kt * s ** 2.25, gear=params.motor_gear_ratio,
                          n_motors=params.n_motors, P_b=params.payload_power_W * s ** 3.5)


@njit
def _motor_terms(Q, omega, Ra, Ke, Kt, gear):
    """One motor: (copper loss [W], electromotive power [W], shaft power Q omega [W],
    current [A], voltage [V]) for shaft torque Q [N m] and shaft speed omega [rad/s]."""
    Qm = Q / gear
    wm = omega * gear
    current = Qm / Kt
    voltage = Ra * current + Ke * wm
    return Ra * current * current, Ke / Kt * Qm * wm, Q * omega, current, voltage


def motor_power(Q: float, omega: float, motor: MotorConstants) -> float:
    """Electrical power of one motor [W] for shaft torque Q [N m], shaft speed omega [rad/s]
    (eq. 6, 7, 9; P_b not included)."""
    cu, emf, _, _, _ = _motor_terms(float(Q), float(omega), motor.Ra, motor.Ke, motor.Kt,
                                    motor.gear)
    return cu + emf


class MotorEnergy:
    """Running integrals of the drive's electrical model over a run (all [J]).

    ``add(dt, Q, omega)`` takes arrays of the motors' shaft torques [N m] and speeds [rad/s],
    held over dt [s] (rectangle rule). ``electrical_J`` = copper + electromotive + payload.
    """

    def __init__(self, motor: MotorConstants):
        self.motor = motor
        self.electrical_J = 0.0
        self.copper_J = 0.0
        self.electromotive_J = 0.0
        self.mechanical_J = 0.0
        self.payload_J = 0.0

    def add(self, dt: float, Q: np.ndarray, omega: np.ndarray) -> float:
        """Integrate one interval; returns the vessel's electrical power [W]."""
        m = self.motor
        p_cu = p_emf = p_mech = 0.0
        for q, w in zip(np.atleast_1d(Q), np.atleast_1d(omega)):
            cu, emf, mech, _, _ = _motor_terms(float(q), float(w), m.Ra, m.Ke, m.Kt, m.gear)
            p_cu += cu
            p_emf += emf
            p_mech += mech
        power = p_cu + p_emf + m.P_b
        self.copper_J += p_cu * dt
        self.electromotive_J += p_emf * dt
        self.mechanical_J += p_mech * dt
        self.payload_J += m.P_b * dt
        self.electrical_J += power * dt
        return power
