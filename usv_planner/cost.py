"""The paper's cost model (§4.2-4.8), each term its own function with its equation number.

A path is an array of rows ``(t [s], x [m], y [m], heading [rad], speed [m/s])``; row 0 is the
start. Step ``k`` goes from row ``k-1`` to row ``k`` at speed ``rows[k, 4]`` (one of the four
speed modes) and arrives at time ``rows[k, 0]``; a stop step keeps the position.

The per-step primitive ``step_zone`` is a numba kernel shared by the optimizers' kernels; the
ship-domain geometry (``pack_vessels``, ``zone_at``) is :mod:`usv_interfaces_py.domain`'s,
so that every optimizer and these functions compute one objective.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py._jit import njit
from usv_interfaces_py.grid import nearest_mode
from usv_interfaces_py.domain import (V_A, V_B, V_C, V_COS, V_REACH, V_SIN, V_SPEED, V_VX, V_VY,
                                      V_X, V_Y)

# Cost vector layout returned by the kernels' evaluation.
C_OF, C_ENERGY, C_TIME, C_PICI, C_DTETA, C_STOP, C_DIST, C_FEASIBLE, C_VIOL = range(9)
N_COST = 9


@njit
def step_zone(x0, y0, x1, y1, t0, dt, substeps, vessels, zone_p, blue2, green2):
    """Zones along one step, sampled at ``substeps`` equal fractions (eq. 18's P_i C_i).

    Returns ``(red, sum of P_i * C_i)`` where each sample stands for ``dt / substeps`` seconds.
    A vessel whose green zone cannot reach the step at all is skipped with one test.
    """
    red = False
    pc = 0.0
    xm = 0.5 * (x0 + x1)
    ym = 0.5 * (y0 + y1)
    tm = t0 + 0.5 * dt
    half = 0.5 * (abs(x1 - x0) + abs(y1 - y0))  # >= half the step length
    for i in range(vessels.shape[0]):
        vx = vessels[i, V_VX]
        vy = vessels[i, V_VY]
        dx = xm - (vessels[i, V_X] + vx * tm)
        dy = ym - (vessels[i, V_Y] + vy * tm)
        slack = vessels[i, V_REACH] + half + 0.5 * dt * vessels[i, V_SPEED]
        if dx * dx + dy * dy > slack * slack:
            continue
        ci = vessels[i, V_COS]
        si = vessels[i, V_SIN]
        for k in range(1, substeps + 1):
            f = k / substeps
            t = t0 + f * dt
            ex = x0 + f * (x1 - x0) - (vessels[i, V_X] + vx * t)
            ey = y0 + f * (y1 - y0) - (vessels[i, V_Y] + vy * t)
            along = (ex * ci + ey * si - vessels[i, V_C]) / vessels[i, V_A]
            across = (-ex * si + ey * ci) / vessels[i, V_B]
            q = along * along + across * across
            if q <= 1.0:
                red = True
                pc += zone_p[0] * (dt / substeps)
            elif q <= blue2:
                pc += zone_p[1] * (dt / substeps)
            elif q <= green2:
                pc += zone_p[2] * (dt / substeps)
    return red, pc


def speed_modes_of(rows: np.ndarray, speeds) -> np.ndarray:
    """Index of each row's speed among the speed modes."""
    return nearest_mode(speeds, np.asarray(rows)[:, 4].reshape(-1))


def energy_J(rows: np.ndarray, power_W, accel_J, speeds, turn_J=None) -> float:
    """Energy of a path [J] (eq. 4-9 through the vessel model; SPEC §5 "Energy").

    Each step draws the steady electrical power of its speed mode (``power_W``, eq. 9 with the
    thrust that holds that speed and the payload P_b) for its duration, plus the extra
    energy ``accel_J[from, to]`` that accelerating to it takes (from a stop included), plus
    ``turn_J[mode]`` [J per degree] times its heading change (#10 item 2; None: turns free).
    """
    modes = speed_modes_of(rows, speeds)
    dt = np.diff(rows[:, 0])
    turn = np.degrees(np.abs((np.diff(rows[:, 3]) + math.pi) % (2 * math.pi) - math.pi))
    e = 0.0
    for k in range(1, len(rows)):
        e += power_W[modes[k]] * dt[k - 1] + accel_J[modes[k - 1], modes[k]]
        if turn_J is not None:
            e += turn_J[modes[k]] * turn[k - 1]
    return float(e)


def travel_time_s(rows: np.ndarray) -> float:
    """Travel time [s]: arrival time at the goal (F2 of eq. 17)."""
    return float(rows[-1, 0] - rows[0, 0])


def travel_distance_m(rows: np.ndarray) -> float:
    """Length of the path [m]."""
    return float(np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2])).sum())


def island_pici(rows: np.ndarray, static_obstacles, domain, substeps: int = 3) -> float:
    """The islands' share of Sigma P_i C_i (#10 item 5): an island of radius R is blue out to
    R + blue_scale * SD and green out to R + green_scale * SD (SD the domain's
    ``usv_safety_distance``; inside R + SD is the red wall of eq. 11), each sample standing
    for 1 / ``substeps`` of its step's time (a stop: its point, the whole step)."""
    obs = np.asarray(static_obstacles, dtype=np.float64).reshape(-1, 3)
    if len(obs) == 0:
        return 0.0
    sd = domain.usv_safety_distance

    def p_at(x, y):
        d = (np.hypot(x - obs[:, 0], y - obs[:, 1]) - obs[:, 2]).min()
        return (domain.p_blue if d <= domain.blue_scale * sd else
                domain.p_green if d <= domain.green_scale * sd else 0.0)

    pc = 0.0
    for k in range(1, len(rows)):
        (x0, y0), (x1, y1) = rows[k - 1, 1:3], rows[k, 1:3]
        dt = rows[k, 0] - rows[k - 1, 0]
        if x0 == x1 and y0 == y1:
            pc += p_at(x0, y0) * dt
            continue
        for j in range(1, substeps + 1):
            f = j / substeps
            pc += p_at(x0 + f * (x1 - x0), y0 + f * (y1 - y0)) * dt / substeps
    return float(pc)


def sum_pici(rows: np.ndarray, vessels_packed: np.ndarray, domain, substeps: int = 3,
             static_obstacles=None):
    """Sigma P_i C_i (eq. 18) and whether the path enters a red zone (eq. 10 violated).

    P_i is the zone's probability, C_i the time spent there, sampled ``substeps`` times a step;
    with ``static_obstacles``, the islands' zones too (:func:`island_pici`).
    """
    zone_p = np.array([domain.p_red, domain.p_blue, domain.p_green])
    red = False
    pc = 0.0
    for k in range(1, len(rows)):
        r, p = step_zone(rows[k - 1, 1], rows[k - 1, 2], rows[k, 1], rows[k, 2], rows[k - 1, 0],
                         rows[k, 0] - rows[k - 1, 0], substeps, vessels_packed, zone_p,
                         domain.blue_scale ** 2, domain.green_scale ** 2)
        red = red or r
        pc += p
    if static_obstacles is not None:
        pc += island_pici(rows, static_obstacles, domain, substeps)
    return float(pc), bool(red)


def delta_teta(rows: np.ndarray) -> float:
    """Smoothness coefficient, eq. 16: (1/45) * sum |theta_i - theta_{i-1}| in degrees."""
    d = np.diff(rows[:, 3])
    d = (d + math.pi) % (2 * math.pi) - math.pi
    return float(np.degrees(np.abs(d)).sum() / 45.0)


def stop_time_s(rows: np.ndarray) -> float:
    """Total time in stop, eq. 19's Sigma TiS [s]."""
    dt = np.diff(rows[:, 0])
    return float(dt[rows[1:, 4] == 0.0].sum())


def normalisation(e_ref: float, t_ref: float) -> tuple[float, float]:
    """S1 = 1 / (2 E_ref), S2 = 1 / (2 T_ref) (our reading of §4.6, SPEC §5)."""
    return 1.0 / (2.0 * e_ref), 1.0 / (2.0 * t_ref)


def cost_function(energy, time, pici, dteta, weights, s1, s2) -> float:
    """CF = W1 S1 F1 + W2 S2 F2 + W3 S3 F3 + W4 S4 F4 (eq. 17), S3 = S4 = 1."""
    return (weights.energy * s1 * energy + weights.time * s2 * time
            + weights.collision * pici + weights.delta_teta * dteta)


def total_penalty(pici, stop_time, weights) -> float:
    """Eq. 20 read as W_collision * Sigma P_i C_i + W_stop * Sigma TiS (SPEC §5)."""
    return weights.penalty_collision * pici + weights.penalty_stop * stop_time


def objective(energy, time, pici, dteta, stop_time, weights, s1, s2) -> float:
    """OF = CF + total penalty (§4.8)."""
    return (cost_function(energy, time, pici, dteta, weights, s1, s2)
            + total_penalty(pici, stop_time, weights))
