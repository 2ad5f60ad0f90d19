"""CyberShip II 3-DOF nonlinear manoeuvring model with propellers, rudders and bow thruster.

Reference: Skjetne, Smogeli & Fossen (2004), Modeling, Identification, and Adaptive
Maneuvering of CyberShip II, MIC 25(1):3-27; Fossen (2011), Handbook of Marine Craft
Hydrodynamics and Motion Control, eq. 7.19:

    eta_dot = R(psi) nu,     M nu_dot + C(nu) nu + D(nu) nu = tau

with M = M_RB + M_A, C = C_RB + C_A, D(nu) of SPEC §6, and tau from two main propellers
(forward/reverse thrust model), two rudders in their slipstream (lift model, +-35 deg) and a
bow thruster. Actuators are saturated and rate limited. All coefficients are Froude-scaled
from the model (lambda = 1) to the simulated scale. Integration: fixed-step RK4 in numba,
augmented with the drive's energy integrals (:mod:`usv_sim.motor`).

Internally NED / body x-forward, y-starboard (Fossen). The public state is ENU (REP 103):
``eta = (x east [m], y north [m], yaw [rad] CCW from +x)``, ``nu = (u forward [m/s],
v left [m/s], r CCW [rad/s])``. A positive rudder angle turns the ship to port (CCW,
positive ENU yaw rate); a positive bow-thruster speed pushes the bow to starboard.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_interfaces_py._jit import njit
from usv_interfaces_py.vessel import VesselParams

from .motor import _motor_terms, motor_constants

__all__ = ['CyberShip2', 'ActuatorCommand', 'scaled_coefficients', 'FROUDE_EXPONENTS',
           'enu_to_ned', 'ned_to_enu', 'STATE_SIZE', 'LOG_COLUMNS']

#: Froude exponent k of each model-scale coefficient: value(lambda) = value(1) * lambda^k.
FROUDE_EXPONENTS = {
    'm': 3, 'Iz': 5, 'xg': 1, 'length': 1, 'beam': 1,
    'X_udot': 3, 'Y_vdot': 3, 'Y_rdot': 4, 'N_vdot': 4, 'N_rdot': 5,
    'X_u': 2.5, 'X_uu': 2, 'X_uuu': 1.5, 'Y_v': 2.5, 'Y_vv': 2, 'Y_rv': 3, 'Y_r': 3.5,
    'Y_vr': 3, 'Y_rr': 4, 'N_v': 3.5, 'N_vv': 3, 'N_rv': 4, 'N_r': 4.5, 'N_vr': 4, 'N_rr': 5,
    'T_nn_fwd': 4, 'T_nu_fwd': 3, 'T_nn_rev': 4, 'T_nu_rev': 3, 'prop_x': 1, 'prop_y': 1,
    'prop_diameter': 1, 'slipstream_ku': 0, 'rho_water': 0, 'kq_over_kt': 0,
    'L_d_fwd': 2, 'L_dd_fwd': 2, 'L_d_rev': 2, 'L_dd_rev': 2, 'rudder_x': 1, 'rudder_y': 1,
    'T_bow': 4, 'bow_x': 1,
    'n_max': -0.5, 'n_min': -0.5, 'n_rate_max': -1, 'n_bow_max': -0.5, 'n_bow_rate_max': -1,
}
_HYDRO = tuple(FROUDE_EXPONENTS)
# coefficient vector: the hydro names, then delta_max [rad], delta_rate_max [rad/s] (scaled),
# then the motor constants Ra, Ke, Kt, gear, n_motors, P_b at this scale.
_NAMES = _HYDRO + ('delta_max', 'delta_rate_max', 'Ra', 'Ke', 'Kt', 'gear', 'n_motors', 'P_b')
_I = {name: i for i, name in enumerate(_NAMES)}
(M_, IZ, XG, _, _, XUD, YVD, YRD, NVD, NRD, XU, XUU, XUUU, YV, YVV, YRV, YR, YVR, YRR, NV, NVV,
 NRV, NR, NVR, NRR, TNNF, TNUF, TNNR, TNUR, PX, PY, PD, KU, RHO, KQ, LDF, LDDF, LDR, LDDR, RX,
 RY, TB, BX, NMAX, NMIN, NRATE, NBMAX, NBRATE, DMAX, DRATE, RA, KE, KT, GEAR, NMOT, PB) = range(
    len(_NAMES))

#: State vector: N, E, psi (NED), u, v, r (NED body), actuators n_port, n_stbd [rev/s],
#: delta_port, delta_stbd [rad], n_bow [rev/s], then energy integrals [J]: electrical (incl.
#: P_b), copper, electromotive, shaft (Q omega), payload; then time [s].
STATE_SIZE = 17
_NRB = 6  # rigid-body states
_E0 = 11  # first energy state
_T = 16
#: Columns of the log (ENU): t, x, y, yaw, u, v, r, n_port, n_stbd, delta_port, delta_stbd,
#: n_bow, electrical power [W], electrical energy [J].
LOG_COLUMNS = ('t', 'x', 'y', 'yaw', 'u', 'v', 'r', 'n_port', 'n_stbd', 'delta_port',
               'delta_stbd', 'n_bow', 'power_W', 'energy_J')


def scaled_coefficients(params: VesselParams, scale: float | None = None) -> np.ndarray:
    """The kernel's coefficient vector, Froude-scaled from the model to ``scale``.

    ``scale`` [-] defaults to ``params.scale_lambda``; ``scale=1`` is the laboratory model.
    """
    lam = params.scale_lambda if scale is None else float(scale)
    if not (math.isfinite(lam) and lam > 0):
        raise ValueError(f'scale = {scale!r}: must be a finite number > 0')
    c = np.empty(len(_NAMES))
    for i, name in enumerate(_HYDRO):
        c[i] = getattr(params, name) * lam ** FROUDE_EXPONENTS[name]
    c[DMAX] = params.delta_max
    c[DRATE] = params.delta_rate_max / math.sqrt(lam)
    c[RA:] = motor_constants(params, lam).as_array()
    return c


@njit
def _thrust(c, n, u):
    """Main-propeller thrust [N] for n [rev/s], surge u [m/s] (Skjetne et al. 2004)."""
    n_bar_u = max(0.0, c[TNUF] / c[TNNF] * u)
    n_bar_l = min(0.0, c[TNUR] / c[TNNR] * u)
    if n >= n_bar_u:
        return c[TNNF] * abs(n) * n - c[TNUF] * abs(n) * u
    if n <= n_bar_l:
        return c[TNNR] * abs(n) * n - c[TNUR] * abs(n) * u
    return 0.0


@njit
def _rudder_lift(c, delta, thrust, u):
    """Lift [N] of one rudder in its propeller's slipstream (Skjetne et al. 2004)."""
    if u >= 0.0:
        d = c[PD]
        u_inf = math.sqrt(max(0.0, 8.0 / (math.pi * c[RHO] * d * d) * thrust + u * u))
        u_rud = u + c[KU] * (u_inf - u)
    else:
        u_rud = u
    if u_rud >= 0.0:
        return (c[LDF] * delta - c[LDDF] * abs(delta) * delta) * abs(u_rud) * u_rud
    return (c[LDR] * delta - c[LDDR] * abs(delta) * delta) * abs(u_rud) * u_rud


@njit
def _deriv(c, x, dx):
    """dx = f(x) for the rigid-body and energy states; actuators are held (x[6:11])."""
    psi, u, v, r = x[2], x[3], x[4], x[5]
    n1, n2, d1, d2, n3 = x[6], x[7], x[8], x[9], x[10]
    t1 = _thrust(c, n1, u)
    t2 = _thrust(c, n2, u)
    t3 = c[TB] * abs(n3) * n3
    l1 = _rudder_lift(c, d1, t1, u)
    l2 = _rudder_lift(c, d2, t2, u)
    # tau: port propeller at y = -PY, starboard at +PY (N = x Fy - y Fx)
    tx = t1 + t2
    ty = l1 + l2 + t3
    tn = c[PY] * (t1 - t2) + c[BX] * t3 + c[RX] * (l1 + l2)
    m, xg = c[M_], c[XG]
    # C(nu) nu = (C_RB + C_A) nu (Fossen 2011, eq. 6.43, 6.54)
    a = 0.5 * (c[NVD] + c[YRD])
    c13 = -m * (xg * r + v) + c[YVD] * v + a * r
    c23 = (m - c[XUD]) * u
    c1 = c13 * r
    c2 = c23 * r
    c3 = -c13 * u - c23 * v
    # D(nu) nu (SPEC §6)
    d11 = -c[XU] - c[XUU] * abs(u) - c[XUUU] * u * u
    d22 = -c[YV] - c[YVV] * abs(v) - c[YRV] * abs(r)
    d23 = -c[YR] - c[YVR] * abs(v) - c[YRR] * abs(r)
    d32 = -c[NV] - c[NVV] * abs(v) - c[NRV] * abs(r)
    d33 = -c[NR] - c[NVR] * abs(v) - c[NRR] * abs(r)
    f1 = tx - c1 - d11 * u
    f2 = ty - c2 - d22 * v - d23 * r
    f3 = tn - c3 - d32 * v - d33 * r
    m11 = m - c[XUD]
    m22 = m - c[YVD]
    m23 = m * xg - c[YRD]
    m32 = m * xg - c[NVD]
    m33 = c[IZ] - c[NRD]
    det = m22 * m33 - m23 * m32
    cs, sn = math.cos(psi), math.sin(psi)
    dx[0] = u * cs - v * sn
    dx[1] = u * sn + v * cs
    dx[2] = r
    dx[3] = f1 / m11
    dx[4] = (m33 * f2 - m23 * f3) / det
    dx[5] = (m22 * f3 - m32 * f2) / det
    # drive energy (eq. 4-9): shaft torque Q = (K_Q/K_T) D T, shaft speed 2 pi n
    kd = c[KQ] * c[PD]
    cu_a, emf_a, mech_a, _, _ = _motor_terms(kd * t1, 2.0 * math.pi * n1, c[RA], c[KE], c[KT],
                                             c[GEAR])
    cu_b, emf_b, mech_b, _, _ = _motor_terms(kd * t2, 2.0 * math.pi * n2, c[RA], c[KE], c[KT],
                                             c[GEAR])
    dx[12] = cu_a + cu_b
    dx[13] = emf_a + emf_b
    dx[14] = mech_a + mech_b
    dx[15] = c[PB]
    dx[11] = dx[12] + dx[13] + dx[15]


@njit
def _rate_limit(x, target, lo, hi, rate, dt):
    t = min(max(target, lo), hi)
    step = rate * dt
    return x + min(max(t - x, -step), step)


@njit
def _step(c, x, cmd, dt, k1, k2, k3, k4, tmp):
    """One step of dt [s]: rate-limited actuators, then RK4 on rigid body and energy."""
    x[6] = _rate_limit(x[6], cmd[0], c[NMIN], c[NMAX], c[NRATE], dt)
    x[7] = _rate_limit(x[7], cmd[1], c[NMIN], c[NMAX], c[NRATE], dt)
    x[8] = _rate_limit(x[8], cmd[2], -c[DMAX], c[DMAX], c[DRATE], dt)
    x[9] = _rate_limit(x[9], cmd[3], -c[DMAX], c[DMAX], c[DRATE], dt)
    x[10] = _rate_limit(x[10], cmd[4], -c[NBMAX], c[NBMAX], c[NBRATE], dt)
    for i in range(_E0, _E0 + 5):
        tmp[i] = 0.0
    for i in range(6, 11):
        tmp[i] = x[i]
    _deriv(c, x, k1)
    for i in range(_NRB):
        tmp[i] = x[i] + 0.5 * dt * k1[i]
    _deriv(c, tmp, k2)
    for i in range(_NRB):
        tmp[i] = x[i] + 0.5 * dt * k2[i]
    _deriv(c, tmp, k3)
    for i in range(_NRB):
        tmp[i] = x[i] + dt * k3[i]
    _deriv(c, tmp, k4)
    for i in range(_NRB):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    for i in range(_E0, _E0 + 5):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    x[_T] += dt


@njit
def _log_row(c, x, row, k):
    _deriv(c, x, k)
    row[0] = x[_T]
    row[1] = x[1]
    row[2] = x[0]
    row[3] = 0.5 * math.pi - x[2]
    row[4] = x[3]
    row[5] = -x[4]
    row[6] = -x[5]
    for i in range(5):
        row[7 + i] = x[6 + i]
    row[12] = k[11]
    row[13] = x[11]


@njit
def _run(c, x, commands, dt, n, log, log_start):
    """Advance n steps; command row i (or row 0 if there is only one) drives step i.
    Writes one log row per step into log[log_start + i] when log has that row."""
    k1 = np.empty(STATE_SIZE)
    k2 = np.empty(STATE_SIZE)
    k3 = np.empty(STATE_SIZE)
    k4 = np.empty(STATE_SIZE)
    tmp = np.empty(STATE_SIZE)
    for i in range(n):
        cmd = commands[i] if commands.shape[0] > 1 else commands[0]
        _step(c, x, cmd, dt, k1, k2, k3, k4, tmp)
        if log.shape[0] > log_start + i:
            _log_row(c, x, log[log_start + i], k1)


@njit
def _run_const(c, x, cmd, dt, n):
    """Advance n steps with one command, no log (the fast path)."""
    k1 = np.empty(STATE_SIZE)
    k2 = np.empty(STATE_SIZE)
    k3 = np.empty(STATE_SIZE)
    k4 = np.empty(STATE_SIZE)
    tmp = np.empty(STATE_SIZE)
    for _ in range(n):
        _step(c, x, cmd, dt, k1, k2, k3, k4, tmp)


@njit
def _outputs(c, x, out):
    """Instantaneous drive quantities at state x into out: T_port, T_stbd [N], Q_port,
    Q_stbd [N m], omega_port, omega_stbd [rad/s], I_port, I_stbd [A], V_port, V_stbd [V],
    P_elec, P_copper, P_emf, P_shaft, P_b [W]."""
    u = x[3]
    kd = c[KQ] * c[PD]
    for j in range(2):
        t = _thrust(c, x[6 + j], u)
        w = 2.0 * math.pi * x[6 + j]
        cu, emf, mech, cur, volt = _motor_terms(kd * t, w, c[RA], c[KE], c[KT], c[GEAR])
        out[j] = t
        out[2 + j] = kd * t
        out[4 + j] = w
        out[6 + j] = cur
        out[8 + j] = volt
        if j == 0:
            out[11] = cu
            out[12] = emf
            out[13] = mech
        else:
            out[11] += cu
            out[12] += emf
            out[13] += mech
    out[14] = c[PB]
    out[10] = out[11] + out[12] + out[14]


_NO_LOG = np.empty((0, len(LOG_COLUMNS)))


def ned_to_enu(eta_ned: np.ndarray, nu_ned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, E, psi), (u, v, r) NED -> (x east, y north, yaw CCW), (u, v left, r CCW) ENU."""
    n, e, psi = eta_ned
    u, v, r = nu_ned
    yaw = math.atan2(math.sin(0.5 * math.pi - psi), math.cos(0.5 * math.pi - psi))
    return np.array([e, n, yaw]), np.array([u, -v, -r])


def enu_to_ned(eta_enu: np.ndarray, nu_enu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`ned_to_enu`."""
    x, y, yaw = eta_enu
    u, v, r = nu_enu
    return np.array([y, x, 0.5 * math.pi - yaw]), np.array([u, -v, -r])


@dataclass(frozen=True)
class ActuatorCommand:
    """Actuator set-points at the simulated scale: propeller speeds n_port, n_stbd [rev/s],
    rudder angles delta_port, delta_stbd [rad] (positive turns to port), bow thruster
    n_bow [rev/s]. Saturation and rate limits are applied by the model."""

    n_port: float = 0.0
    n_stbd: float = 0.0
    delta_port: float = 0.0
    delta_stbd: float = 0.0
    n_bow: float = 0.0

    @classmethod
    def straight(cls, n: float, delta: float = 0.0) -> ActuatorCommand:
        return cls(n, n, delta, delta, 0.0)

    def as_array(self) -> np.ndarray:
        return np.array([self.n_port, self.n_stbd, self.delta_port, self.delta_stbd,
                         self.n_bow])


class CyberShip2:
    """CyberShip II at Froude scale ``scale`` (default ``params.scale_lambda``).

    ``eta`` = (x [m], y [m], yaw [rad]) and ``nu`` = (u [m/s], v [m/s], r [rad/s]) in ENU /
    body FLU. ``step(dt, command)`` advances dt [s] with an :class:`ActuatorCommand` (or a
    5-array in its order); ``run(n, dt, command)`` does n steps in one numba call. Each step
    appends a row to a preallocated log (capacity doubles when full; ``log_capacity=0``
    disables logging).
    """

    def __init__(self, params: VesselParams, *, scale: float | None = None,
                 eta: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 nu: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 log_capacity: int = 4096):
        self.params = params
        self.scale = params.scale_lambda if scale is None else float(scale)
        self.coeffs = scaled_coefficients(params, self.scale)
        self.state = np.zeros(STATE_SIZE)
        self.set_state(eta, nu)
        self._log = np.empty((max(0, int(log_capacity)), len(LOG_COLUMNS)))
        self._log_on = log_capacity > 0
        self._n_log = 0
        self._out = np.empty(15)

    # -- state ------------------------------------------------------------------------------
    def set_state(self, eta, nu, actuators=None) -> None:
        """Set pose/velocity (ENU) and optionally actuators (n_port, n_stbd, d_port, d_stbd,
        n_bow); energies and time are kept."""
        e = np.asarray(eta, dtype=float)
        v = np.asarray(nu, dtype=float)
        if e.shape != (3,) or v.shape != (3,) or not (np.all(np.isfinite(e))
                                                      and np.all(np.isfinite(v))):
            raise ValueError(f'eta = {eta!r}, nu = {nu!r}: need 3 finite numbers each')
        en, vn = enu_to_ned(e, v)
        self.state[0:3] = en
        self.state[3:6] = vn
        if actuators is not None:
            a = np.asarray(actuators, dtype=float)
            if a.shape != (5,) or not np.all(np.isfinite(a)):
                raise ValueError(f'actuators = {actuators!r}: need 5 finite numbers')
            self.state[6:11] = a

    @property
    def eta(self) -> np.ndarray:
        """ENU pose (x [m], y [m], yaw [rad] in (-pi, pi])."""
        return ned_to_enu(self.state[0:3], self.state[3:6])[0]

    @property
    def nu(self) -> np.ndarray:
        """Body velocities (u forward [m/s], v left [m/s], r CCW [rad/s])."""
        s = self.state
        return np.array([s[3], -s[4], -s[5]])

    @property
    def actuators(self) -> np.ndarray:
        """Actual n_port, n_stbd [rev/s], delta_port, delta_stbd [rad], n_bow [rev/s]."""
        return self.state[6:11].copy()

    @property
    def time(self) -> float:
        return float(self.state[_T])

    @property
    def energy(self) -> dict[str, float]:
        """Integrals since start [J]: electrical (incl. payload), copper, electromotive,
        shaft (sum Q omega), payload."""
        s = self.state
        return {'electrical_J': float(s[11]), 'copper_J': float(s[12]),
                'electromotive_J': float(s[13]), 'shaft_J': float(s[14]),
                'payload_J': float(s[15])}

    def drive(self) -> dict[str, np.ndarray | float]:
        """Instantaneous thrust [N], shaft torque [N m], shaft speed [rad/s], current [A],
        voltage [V] per main propeller (port, stbd) and electrical power terms [W]."""
        o = self._out
        _outputs(self.coeffs, self.state, o)
        return {'thrust_N': o[0:2].copy(), 'torque_Nm': o[2:4].copy(),
                'omega_rad_s': o[4:6].copy(), 'current_A': o[6:8].copy(),
                'voltage_V': o[8:10].copy(), 'power_W': float(o[10]),
                'copper_W': float(o[11]), 'electromotive_W': float(o[12]),
                'shaft_W': float(o[13]), 'payload_W': float(o[14])}

    @property
    def power_W(self) -> float:
        """Vessel electrical power [W] (both motors + P_b)."""
        _outputs(self.coeffs, self.state, self._out)
        return float(self._out[10])

    # -- stepping ---------------------------------------------------------------------------
    @staticmethod
    def _command(command) -> np.ndarray:
        a = command.as_array() if isinstance(command, ActuatorCommand) else np.asarray(
            command, dtype=np.float64)
        a = np.ascontiguousarray(a, dtype=np.float64)
        if a.shape[-1] != 5 or not np.all(np.isfinite(a)):
            raise ValueError(f'command = {command!r}: need 5 finite numbers (n_port, n_stbd, '
                             'delta_port, delta_stbd, n_bow)')
        return a

    def _reserve(self, k: int) -> None:
        if not self._log_on:
            return
        need = self._n_log + k
        if need > self._log.shape[0]:
            new = np.empty((max(need, 2 * self._log.shape[0]), len(LOG_COLUMNS)))
            new[:self._n_log] = self._log[:self._n_log]
            self._log = new

    def step(self, dt: float, command) -> None:
        """Advance dt [s] with ``command`` held."""
        self.run(1, dt, command)

    def run(self, n_steps: int, dt: float, command) -> None:
        """Advance ``n_steps`` steps of dt [s] in one numba call. ``command`` is one command
        held throughout or an (n_steps, 5) array of per-step commands."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f'dt = {dt!r}: must be a finite number > 0 [s]')
        n = int(n_steps)
        if n <= 0:
            return
        cmd = self._command(command).reshape(-1, 5)
        if cmd.shape[0] not in (1, n):
            raise ValueError(f'command has {cmd.shape[0]} rows, need 1 or n_steps = {n}')
        if not self._log_on:
            if cmd.shape[0] == 1:
                _run_const(self.coeffs, self.state, cmd[0], float(dt), n)
            else:
                _run(self.coeffs, self.state, cmd, float(dt), n, _NO_LOG, 0)
            return
        self._reserve(n)
        _run(self.coeffs, self.state, cmd, float(dt), n, self._log, self._n_log)
        self._n_log += n

    @property
    def log(self) -> np.ndarray:
        """(steps, len(LOG_COLUMNS)) view of the log; columns in :data:`LOG_COLUMNS`."""
        return self._log[:self._n_log]
