"""The PSO baseline (SPEC §5): particles of K waypoints and a speed mode per leg, traced on the
grid and scored with the same objective.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py._jit import njit, njit_inner
from ..cost import C_FEASIBLE, C_OF, C_VIOL, N_COST
from .layout import (A_FP, A_FREE_EDGE, A_GOAL_MASK, A_IP, A_PX, A_PY, F_GOAL_X, F_GOAL_Y,
                     F_PSO_C1, F_PSO_C2, F_PSO_W, F_RES, F_XMAX, F_XMIN, F_YMAX, F_YMIN,
                     I_MAX_STEPS, I_NX, I_NY, I_POP, I_PSO_K, I_START, I_TURN_SPACING)
from .path import copy_rows, copy_vec, evaluate, start_row
from .streams import rng_uniform, stream_start
from .tables import _DIRS


@njit_inner
def trace_waypoints(P, wp, seg_modes, node, dirs, modes, limit):
    """Follow a polyline (PSO's waypoints, then the goal) on the grid with the turn limit.

    At each step the tracker takes, of the three allowed directions, the one whose end is
    nearest the current waypoint, preferring free edges; a waypoint is passed when within
    1.5 cells or when the distance to it has grown by two cells since its closest point.
    Returns the last row index (the path may stop short of the goal or cross obstacles:
    :func:`evaluate` counts that).
    """
    free_edge = P[A_FREE_EDGE]
    goal_mask = P[A_GOAL_MASK]
    ip = P[A_IP]
    fp = P[A_FP]
    nx = ip[I_NX]
    ny = ip[I_NY]
    x_min = fp[F_XMIN]
    y_min = fp[F_YMIN]
    res = fp[F_RES]
    k = 0
    spacing = ip[I_TURN_SPACING]
    last_turn = -100
    n_wp = wp.shape[0]
    for seg in range(n_wp + 1):
        if seg < n_wp:
            tx = wp[seg, 0]
            ty = wp[seg, 1]
        else:
            tx = fp[F_GOAL_X]
            ty = fp[F_GOAL_Y]
        mo = seg_modes[seg]
        mind = np.inf
        while k < limit:
            cur = node[k]
            if seg == n_wp and goal_mask[cur]:
                return k
            dist = math.hypot(P[A_PX][cur] - tx, P[A_PY][cur] - ty)
            if seg < n_wp and (dist <= 1.5 * res or dist > mind + 2.0 * res):
                break
            if dist < mind:
                mind = dist
            best = -1
            best_score = np.inf
            for dd in range(-1, 2):
                if dd != 0 and k + 1 - last_turn < spacing:
                    continue
                d = (dirs[k] + dd) % 16
                ix = cur // ny + _DIRS[d, 0]
                iy = cur % ny + _DIRS[d, 1]
                if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
                    continue
                score = math.hypot(x_min + ix * res - tx, y_min + iy * res - ty)
                if not free_edge[cur, d]:
                    score += 1e4
                if score < best_score:
                    best_score = score
                    best = d
            if best < 0:
                return k
            k += 1
            node[k] = (cur // ny + _DIRS[best, 0]) * ny + cur % ny + _DIRS[best, 1]
            if best != dirs[k - 1]:
                last_turn = k
            dirs[k] = best
            modes[k] = mo
    return k


@njit_inner
def _pso_decode(P, x, wp, seg_modes):
    k = wp.shape[0]
    for i in range(k):
        wp[i, 0] = x[2 * i]
        wp[i, 1] = x[2 * i + 1]
    for i in range(k + 1):
        m = int(x[2 * k + i] + 0.5)
        seg_modes[i] = 1 if m < 1 else (3 if m > 3 else m)


@njit
def run_pso(P, iterations, state, best_node, best_dirs, best_modes, best_times, best_cost, conv,
            stats):
    """PSO baseline (SPEC §5): particles encode K waypoints and a speed mode per leg.

    Global-best PSO with constriction-type inertia and cognitive/social weights (Clerc &
    Kennedy 2002: 0.7298, 1.49618, 1.49618), velocities clamped to 20 % of each range. The
    polyline is traced on the grid (:func:`trace_waypoints`) and scored with the same
    objective; an infeasible trace scores OF + 1000 per violation, so any feasible path beats
    every infeasible one. Returns the best path's last row index (-1: none feasible).

    ``state[0]`` is the run's key (left as it is): particle ``p`` draws its start from stream
    (0, ``p``) and its moves of iteration ``it`` from stream (``it + 1``, ``p``)
    (:func:`stream_start`). The particles move one after the other (each sees the global
    best its predecessors found in the same iteration: asynchronous global-best PSO).
    """
    ip = P[A_IP]
    fp = P[A_FP]
    npart = ip[I_POP]
    K = ip[I_PSO_K]
    S = ip[I_MAX_STEPS]
    dim = 3 * K + 1
    lo = np.empty(dim)
    hi = np.empty(dim)
    for i in range(K):
        lo[2 * i] = fp[F_XMIN]
        hi[2 * i] = fp[F_XMAX]
        lo[2 * i + 1] = fp[F_YMIN]
        hi[2 * i + 1] = fp[F_YMAX]
    for i in range(K + 1):
        lo[2 * K + i] = 0.5
        hi[2 * K + i] = 3.49
    vmax = 0.2 * (hi - lo)
    sx = P[A_PX][ip[I_START]]
    sy = P[A_PY][ip[I_START]]
    gx = fp[F_GOAL_X]
    gy = fp[F_GOAL_Y]
    spread = 0.25 * math.hypot(gx - sx, gy - sy)
    pos = np.zeros((npart, dim))
    vel = np.zeros((npart, dim))
    pbest = np.zeros((npart, dim))
    pbest_f = np.full(npart, np.inf)
    gbest = np.zeros(dim)
    gbest_f = np.inf
    key = state[0]
    pst = np.zeros(1, dtype=np.uint64)
    for p in range(npart):
        stream_start(key, 0, p, pst)
        for i in range(K):
            f = (i + 1.0) / (K + 1.0)
            u1 = max(rng_uniform(pst), 1e-300)
            u2 = rng_uniform(pst)
            rad = math.sqrt(-2.0 * math.log(u1))
            pos[p, 2 * i] = sx + f * (gx - sx) + spread * rad * math.cos(2.0 * math.pi * u2)
            pos[p, 2 * i + 1] = sy + f * (gy - sy) + spread * rad * math.sin(2.0 * math.pi * u2)
        for i in range(K + 1):
            pos[p, 2 * K + i] = lo[2 * K + i] + rng_uniform(pst) * (hi[2 * K + i] - lo[2 * K + i])
        for j in range(dim):
            pos[p, j] = min(max(pos[p, j], lo[j]), hi[j])
            vel[p, j] = (rng_uniform(pst) - 0.5) * vmax[j]
    wp = np.zeros((K, 2))
    seg_modes = np.zeros(K + 1, dtype=np.int64)
    node = np.zeros(S + 1, dtype=np.int64)
    dirs = np.zeros(S + 1, dtype=np.int64)
    modes = np.zeros(S + 1, dtype=np.int64)
    times = np.zeros(S + 1)
    cost = np.zeros(N_COST)
    best_n = -1
    best_cost[C_OF] = np.inf
    w_in = fp[F_PSO_W]
    c1 = fp[F_PSO_C1]
    c2 = fp[F_PSO_C2]
    for it in range(iterations):
        for p in range(npart):
            if it > 0:
                stream_start(key, it + 1, p, pst)
                for j in range(dim):
                    r1 = rng_uniform(pst)
                    r2 = rng_uniform(pst)
                    v = (w_in * vel[p, j] + c1 * r1 * (pbest[p, j] - pos[p, j])
                         + c2 * r2 * (gbest[j] - pos[p, j]))
                    v = min(max(v, -vmax[j]), vmax[j])
                    vel[p, j] = v
                    x = pos[p, j] + v
                    if x < lo[j]:
                        x = lo[j]
                        vel[p, j] = 0.0
                    elif x > hi[j]:
                        x = hi[j]
                        vel[p, j] = 0.0
                    pos[p, j] = x
            _pso_decode(P, pos[p], wp, seg_modes)
            start_row(P, node, dirs, modes, times)
            n = trace_waypoints(P, wp, seg_modes, node, dirs, modes, S)
            evaluate(P, node, dirs, modes, n, times, cost)
            stats[0] += 1
            if cost[C_FEASIBLE] > 0.0:
                fit = cost[C_OF]
                if fit < best_cost[C_OF]:
                    best_n = n
                    copy_rows(node, dirs, modes, times, best_node, best_dirs, best_modes,
                              best_times, n)
                    copy_vec(cost, best_cost)
            else:
                stats[1] += 1
                fit = cost[C_OF] + 1000.0 * cost[C_VIOL]
            if fit < pbest_f[p]:
                pbest_f[p] = fit
                copy_vec(pos[p], pbest[p])
            if fit < gbest_f:
                gbest_f = fit
                copy_vec(pos[p], gbest)
        conv[it] = best_cost[C_OF]
    return best_n
