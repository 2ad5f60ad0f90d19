"""A path's objective and the geometry it needs: clearance to the vessels' domains, the escape
rule (a step out of a red zone), :func:`evaluate` (eq. 4-20) and the row copies the colony and
PSO share.

Path storage: ``node[k]``, ``dirs[k]``, ``modes[k]``, ``times[k]`` for rows ``k = 0..n``; row
0 is the start. A stop step (mode 0) keeps node and direction.
"""

from __future__ import annotations

import math

from usv_interfaces_py._jit import njit, njit_inner
from usv_interfaces_py.domain import V_A, V_B, V_C, V_COS, V_SIN, V_VX, V_VY, V_X, V_Y
from ..cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME, C_VIOL,
                    step_zone)
from .layout import (A_IP, F_BLUE2, F_GREEN2, F_RES, F_STOP_DT, I_ESCAPE_OUT, I_START, I_START_DIR,
                     I_START_MODE, I_SUBSTEPS, I_TURN_SPACING)
from .tables import _DIR_LEN, _TURN_DEG


@njit
def vessel_clearance(vessels, x, y, t, d_static):
    """Eq. 21's D at (x, y) [m] and time t [s]: the smaller of ``d_static`` (the clearance
    beyond the islands' safety distance) and, for every vessel predicted at constant
    velocity, the distance from (x, y) to its domain ellipse along the ray from the ellipse's
    centre (1e-6 inside it)."""
    dmin = d_static
    for i in range(vessels.shape[0]):
        ci = vessels[i, V_COS]
        si = vessels[i, V_SIN]
        ex = x - (vessels[i, V_X] + vessels[i, V_VX] * t) - vessels[i, V_C] * ci
        ey = y - (vessels[i, V_Y] + vessels[i, V_VY] * t) - vessels[i, V_C] * si
        along = (ex * ci + ey * si) / vessels[i, V_A]
        across = (-ex * si + ey * ci) / vessels[i, V_B]
        q = math.sqrt(along * along + across * across)
        if q <= 1.0:
            dv = 1e-6
        else:
            dv = math.sqrt(ex * ex + ey * ey) * (1.0 - 1.0 / q)
        if dv < dmin:
            dmin = dv
    return dmin


@njit
def _q_at(vessels, i, x, y, t):
    """Squared elliptic radius of (x, y) in vessel i's domain at time t (1 on its edge)."""
    ci = vessels[i, V_COS]
    si = vessels[i, V_SIN]
    ex = x - (vessels[i, V_X] + vessels[i, V_VX] * t)
    ey = y - (vessels[i, V_Y] + vessels[i, V_VY] * t)
    along = (ex * ci + ey * si - vessels[i, V_C]) / vessels[i, V_A]
    across = (-ex * si + ey * ci) / vessels[i, V_B]
    return along * along + across * across


@njit
def step_leaves_red(x0, y0, x1, y1, t0, dt, substeps, vessels):
    """Whether a step that meets red zones is a way out (escape plans, ``I_ESCAPE_OUT``):
    every red zone the USV starts the step in, it ends the step deeper out of (a larger
    elliptic radius), and no sample enters a red zone it did not start in."""
    for i in range(vessels.shape[0]):
        q0 = _q_at(vessels, i, x0, y0, t0)
        if q0 <= 1.0:
            if not _q_at(vessels, i, x1, y1, t0 + dt) > q0:
                return False
        else:
            for k in range(1, substeps + 1):
                f = k / substeps
                if _q_at(vessels, i, x0 + f * (x1 - x0), y0 + f * (y1 - y0), t0 + f * dt) <= 1.0:
                    return False
    return True


@njit
def finish_cost(obj_w, e, t, pici, dteta_deg, stop, dist, viol, cost):
    """Fill the cost vector: OF = CF (eq. 17) + penalty (eq. 20) and its terms."""
    dteta = dteta_deg / 45.0
    cost[C_OF] = (obj_w[0] * e + obj_w[1] * t + obj_w[2] * pici + obj_w[3] * dteta
                  + obj_w[4] * pici + obj_w[5] * stop)
    cost[C_ENERGY] = e
    cost[C_TIME] = t
    cost[C_PICI] = pici
    cost[C_DTETA] = dteta
    cost[C_STOP] = stop
    cost[C_DIST] = dist
    cost[C_FEASIBLE] = 1.0 if viol == 0 else 0.0
    cost[C_VIOL] = viol


@njit
def evaluate(P, node, dirs, modes, n, times, cost):
    """Objective and its terms of the path in rows 0..n (eq. 4-20); fills ``times``.

    ``cost`` receives OF, energy [J], time [s], Sigma P_i C_i, DeltaTeta, stop time [s],
    distance [m], feasible (1/0) and the number of violations (static obstacle or bounds,
    red zone, turn limit, goal not reached). OF is computed for infeasible paths too (PSO
    needs it); the colony ranks them last.
    """
    free_edge, clear, log_eta, goal_mask, vessels, zone_p, speeds, power_W, accel_J, obj_w, \
        prior, ip, fp, eta_ls, hdist, px, py, offs, _lm, _vi, turn_J, sz_edge, sz_node = P
    substeps = ip[I_SUBSTEPS]
    res = fp[F_RES]
    stop_dt = fp[F_STOP_DT]
    e = 0.0
    pici = 0.0
    dteta = 0.0
    stop = 0.0
    dist = 0.0
    viol = 0
    spacing = ip[I_TURN_SPACING]
    last_turn = -100
    times[0] = 0.0
    x0 = px[node[0]]
    y0 = py[node[0]]
    for k in range(1, n + 1):
        mo = modes[k]
        d = dirs[k]
        dp = (d - dirs[k - 1]) & 15
        if dp != 0 and dp != 1 and dp != 15:
            viol += 1
        if dp != 0:
            if k - last_turn < spacing:
                viol += 1
            last_turn = k
        if mo == 0:
            dt = stop_dt
            if node[k] != node[k - 1] or d != dirs[k - 1]:
                viol += 1
            stop += dt
        else:
            dt = _DIR_LEN[d] * res / speeds[mo]
            if not free_edge[node[k - 1], d] or node[k - 1] + offs[d] != node[k]:
                viol += 1
            dist += _DIR_LEN[d] * res
        x1 = px[node[k]]
        y1 = py[node[k]]
        e += power_W[mo] * dt + accel_J[modes[k - 1], mo]
        e += turn_J[mo] * _TURN_DEG[dirs[k - 1], d]
        red, pc = step_zone(x0, y0, x1, y1, times[k - 1], dt, substeps, vessels, zone_p,
                            fp[F_BLUE2], fp[F_GREEN2])
        if red and not (ip[I_ESCAPE_OUT] == 1 and step_leaves_red(x0, y0, x1, y1, times[k - 1],
                                                                  dt, substeps, vessels)):
            viol += 1
        pici += pc
        pici += (sz_node[node[k - 1]] if mo == 0 else sz_edge[node[k - 1] * 16 + d]) * dt
        dteta += _TURN_DEG[dirs[k - 1], d]
        times[k] = times[k - 1] + dt
        x0 = x1
        y0 = y1
    if not goal_mask[node[n]]:
        viol += 1
    finish_cost(obj_w, e, times[n], pici, dteta, stop, dist, viol, cost)


@njit_inner
def copy_vec(src, dst):
    """``dst[:] = src`` as a loop (a slice assignment compiles numba's shape-mismatch error,
    string formatting included)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit_inner
def copy_rows(src_node, src_dirs, src_modes, src_times, dst_node, dst_dirs, dst_modes,
              dst_times, n):
    for j in range(n + 1):
        dst_node[j] = src_node[j]
        dst_dirs[j] = src_dirs[j]
        dst_modes[j] = src_modes[j]
        dst_times[j] = src_times[j]


@njit_inner
def start_row(P, node, dirs, modes, times):
    ip = P[A_IP]
    node[0] = ip[I_START]
    dirs[0] = ip[I_START_DIR]
    modes[0] = ip[I_START_MODE]
    times[0] = 0.0
