"""The PSO baseline in pure Python (:mod:`usv_planner._kernels.pso`).
"""

from __future__ import annotations

import math

from .._kernels.layout import (F_GOAL_X, F_GOAL_Y, F_PSO_C1, F_PSO_C2, F_PSO_W, F_RES, F_XMAX,
                               F_XMIN, F_YMAX, F_YMIN, I_MAX_STEPS, I_NX, I_NY, I_POP, I_PSO_K,
                               I_START, I_TURN_SPACING)
from ..cost import C_FEASIBLE, C_OF, C_VIOL
from .path import Arrays, Path, _write_result, evaluate, hypot
from .streams import stream
from .tables import _DXY


def trace_waypoints(pb: Arrays, wp, seg_modes, limit: int) -> Path:
    """The grid path that follows the polyline start -> waypoints -> goal under the yaw limit.

    Each step takes, of the three allowed directions into the grid, the one whose end is
    nearest the current waypoint, a blocked edge scoring 1e4 m more (the first of equals
    wins). A waypoint is passed when within 1.5 cells, or when the distance to it has grown
    by 2 cells beyond the closest approach. The last leg ends in the goal region; the path
    may stop short (dead end, ``limit`` rows), :func:`evaluate` counts that.
    """
    ip, fp = pb.ip, pb.fp
    nx, ny = ip[I_NX], ip[I_NY]
    res = fp[F_RES]
    path = Path.start(pb)
    k = 0
    last_turn = -100
    for seg in range(len(wp) + 1):
        last_leg = seg == len(wp)
        tx, ty = (fp[F_GOAL_X], fp[F_GOAL_Y]) if last_leg else wp[seg]
        mind = math.inf
        while k < limit:
            cur = path.node[k]
            if last_leg and pb.goal_mask[cur]:
                return path
            dist = hypot(pb.px[cur] - tx, pb.py[cur] - ty)
            if not last_leg and (dist <= 1.5 * res or dist > mind + 2.0 * res):
                break
            mind = min(dist, mind)
            ix, iy = cur // ny, cur % ny
            best, best_score = -1, math.inf
            for dd in (-1, 0, 1):
                if dd != 0 and k + 1 - last_turn < ip[I_TURN_SPACING]:
                    continue
                d = (path.dirs[k] + dd) % 16
                jx, jy = ix + _DXY[d][0], iy + _DXY[d][1]
                if not (0 <= jx < nx and 0 <= jy < ny):
                    continue
                score = hypot(fp[F_XMIN] + jx * res - tx, fp[F_YMIN] + jy * res - ty)
                if not pb.free_edge[cur][d]:
                    score += 1e4
                if score < best_score:
                    best, best_score = d, score
            if best < 0:
                return path
            if best != path.dirs[k]:
                last_turn = k + 1
            path.append((ix + _DXY[best][0]) * ny + iy + _DXY[best][1], best, seg_modes[seg],
                        0.0)
            k += 1
    return path


def run_pso(P, iterations, state, best_node, best_dirs, best_modes, best_times, best_cost, conv,
            stats):
    """PSO baseline (SPEC §5), the kernel's signature and outputs; returns the best path's last
    row index, -1 when no particle traced a feasible path.

    A particle is K waypoints (x, y) and a speed mode per leg (a real in [0.5, 3.49], rounded).
    Waypoints start around the straight start-goal line (Gaussian, Box-Muller, sigma a quarter
    of its length), modes uniform, velocities uniform within +-vmax/2; vmax is 20 % of each
    range. Global-best PSO (inertia w, cognitive c1, social c2), positions clamped to the
    range with the velocity zeroed there. Fitness: the traced path's objective, plus 1000 per
    violation when infeasible.
    """
    pb = Arrays.from_kernel_args(P)
    ip, fp = pb.ip, pb.fp
    key = int(state[0])  # particle p: stream(key, 0, p) to start, stream(key, it + 1, p) to move
    npart = ip[I_POP]
    K = ip[I_PSO_K]
    S = ip[I_MAX_STEPS]
    dim = 3 * K + 1
    lo = [fp[F_XMIN], fp[F_YMIN]] * K + [0.5] * (K + 1)
    hi = [fp[F_XMAX], fp[F_YMAX]] * K + [3.49] * (K + 1)
    vmax = [0.2 * (h - l) for l, h in zip(lo, hi)]
    sx, sy = pb.px[ip[I_START]], pb.py[ip[I_START]]
    gx, gy = fp[F_GOAL_X], fp[F_GOAL_Y]
    spread = 0.25 * hypot(gx - sx, gy - sy)
    pos, vel = [], []
    for p in range(npart):
        rng = stream(key, 0, p)
        x = [0.0] * dim
        for i in range(K):
            f = (i + 1.0) / (K + 1.0)
            u1 = max(rng.uniform(), 1e-300)
            u2 = rng.uniform()
            rad = math.sqrt(-2.0 * math.log(u1))
            x[2 * i] = sx + f * (gx - sx) + spread * rad * math.cos(2.0 * math.pi * u2)
            x[2 * i + 1] = sy + f * (gy - sy) + spread * rad * math.sin(2.0 * math.pi * u2)
        for i in range(2 * K, dim):
            x[i] = lo[i] + rng.uniform() * (hi[i] - lo[i])
        v = [0.0] * dim
        for j in range(dim):
            x[j] = min(max(x[j], lo[j]), hi[j])
            v[j] = (rng.uniform() - 0.5) * vmax[j]
        pos.append(x)
        vel.append(v)
    pbest = [[0.0] * dim for _ in range(npart)]
    pbest_f = [math.inf] * npart
    gbest = [0.0] * dim
    gbest_f = math.inf
    best: Path | None = None
    best_vec = [float(v) for v in best_cost]
    best_vec[C_OF] = math.inf
    w_in, c1, c2 = fp[F_PSO_W], fp[F_PSO_C1], fp[F_PSO_C2]
    st = [int(v) for v in stats]
    for it in range(iterations):
        for p in range(npart):
            x, v = pos[p], vel[p]
            if it > 0:
                rng = stream(key, it + 1, p)
                for j in range(dim):
                    r1 = rng.uniform()
                    r2 = rng.uniform()
                    vj = (w_in * v[j] + c1 * r1 * (pbest[p][j] - x[j])
                          + c2 * r2 * (gbest[j] - x[j]))
                    vj = min(max(vj, -vmax[j]), vmax[j])
                    v[j] = vj
                    xj = x[j] + vj
                    if xj < lo[j]:
                        xj, v[j] = lo[j], 0.0
                    elif xj > hi[j]:
                        xj, v[j] = hi[j], 0.0
                    x[j] = xj
            wp = [(x[2 * i], x[2 * i + 1]) for i in range(K)]
            seg_modes = [min(max(int(x[2 * K + i] + 0.5), 1), 3) for i in range(K + 1)]
            path = trace_waypoints(pb, wp, seg_modes, S)
            cost = evaluate(pb, path)
            st[0] += 1
            if cost[C_FEASIBLE] > 0.0:
                fit = cost[C_OF]
                if fit < best_vec[C_OF]:
                    best, best_vec = path, cost
            else:
                st[1] += 1
                fit = cost[C_OF] + 1000.0 * cost[C_VIOL]
            if fit < pbest_f[p]:
                pbest_f[p] = fit
                pbest[p] = list(x)
            if fit < gbest_f:
                gbest_f = fit
                gbest = list(x)
        conv[it] = best_vec[C_OF]
    return _write_result(best, best_vec, st, stats, best_node, best_dirs, best_modes,
                         best_times, best_cost)
