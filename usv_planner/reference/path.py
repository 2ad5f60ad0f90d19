"""The problem and a path as Python lists, a path's objective (eq. 4-20) and the geometry it needs,
in pure Python (:mod:`usv_planner._kernels.path`).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from dataclasses import dataclass, field

import numpy as np

from .._kernels.layout import (F_BLUE2, F_GREEN2, F_RES, F_STOP_DT, I_ESCAPE_OUT, I_START,
                               I_START_DIR, I_START_MODE, I_SUBSTEPS, I_TURN_SPACING)
from ..cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME, C_VIOL,
                    N_COST, V_A, V_B, V_C, V_COS, V_SIN, V_VX, V_VY, V_X, V_Y)
from .tables import _LEN, _TURN


def _c_hypot():
    try:
        libm = ctypes.CDLL(ctypes.util.find_library('m') or 'libm.so.6')
        f = libm.hypot
    except (OSError, AttributeError):  # pragma: no cover - no C library: last-bit differences
        return math.hypot
    f.restype = ctypes.c_double
    f.argtypes = (ctypes.c_double, ctypes.c_double)

    def hypot(x: float, y: float) -> float:
        if math.isinf(x) or math.isinf(y):
            return math.inf
        return f(x, y)
    return hypot


#: sqrt(x**2 + y**2) as numba computes it (the C library's hypot), see the module docstring.
hypot = _c_hypot()


@dataclass


class Arrays:
    """The kernels' problem tuple ``P`` as Python lists (see
    ``usv_planner.problem.Problem.kernel_args``)."""

    free_edge: list
    clear: list
    log_eta: list
    goal_mask: list
    vessels: list
    zone_p: list
    speeds: list
    power_W: list
    accel_J: list
    obj_w: list
    prior: list
    ip: list
    fp: list
    eta_ls: list
    hdist: list
    px: list
    py: list
    offs: list
    log_move: list  # -log(detour + res / 2) of each move node * 16 + d (``progress`` eta)
    viable: list  # whether state node * 16 + d can still reach the goal (see viable_states)
    turn_J: list  # extra energy [J] per degree of heading change, per speed mode
    sz_edge: list  # islands' zone P per second along move node * 16 + d (eq. 18, #10)
    sz_node: list  # the same at a node (a stop)

    @classmethod
    def from_kernel_args(cls, P) -> Arrays:
        return cls(*(np.asarray(a).tolist() for a in P[:23]))

    @property
    def res(self) -> float:
        return self.fp[F_RES]


@dataclass


class Path:
    """Rows 0..n of a grid path: node index, direction index, speed mode, arrival time [s]."""

    node: list = field(default_factory=list)
    dirs: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    times: list = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.node) - 1

    def append(self, node: int, d: int, mode: int, t: float) -> None:
        self.node.append(node)
        self.dirs.append(d)
        self.modes.append(mode)
        self.times.append(t)

    def rows(self, k: int) -> Path:
        """A copy of rows 0..k."""
        return Path(self.node[:k + 1], self.dirs[:k + 1], self.modes[:k + 1],
                    self.times[:k + 1])

    @classmethod
    def start(cls, pb: Arrays) -> Path:
        return cls([pb.ip[I_START]], [pb.ip[I_START_DIR]], [pb.ip[I_START_MODE]], [0.0])

    @classmethod
    def from_arrays(cls, node, dirs, modes, times, n: int) -> Path:
        return cls([int(v) for v in node[:n + 1]], [int(v) for v in dirs[:n + 1]],
                   [int(v) for v in modes[:n + 1]], [float(v) for v in times[:n + 1]])

    def write(self, node, dirs, modes, times) -> None:
        for k in range(self.n + 1):
            node[k] = self.node[k]
            dirs[k] = self.dirs[k]
            modes[k] = self.modes[k]
            times[k] = self.times[k]


def step_zone(pb: Arrays, x0, y0, x1, y1, t0, dt) -> tuple[bool, float]:
    """Zones met along one step (eq. 10, 18; §4.4): ``(red, sum of P_i C_i)``.

    The USV moves in a straight line from (x0, y0) at t0 to (x1, y1) at t0 + dt; it is sampled
    at fractions k / substeps, k = 1..substeps, each sample standing for dt / substeps
    seconds. A sample is in a vessel's red zone when inside its domain ellipse (the vessel
    predicted at constant velocity), blue or green inside the ellipse scaled by the blue or
    green factor. Every sample of every vessel is tested (the kernel skips far vessels first);
    the sum runs vessel by vessel, then sample by sample, as the kernel's does.
    """
    substeps = pb.ip[I_SUBSTEPS]
    blue2 = pb.fp[F_BLUE2]
    green2 = pb.fp[F_GREEN2]
    p_red, p_blue, p_green = pb.zone_p
    red = False
    pc = 0.0
    for v in pb.vessels:
        for k in range(1, substeps + 1):
            f = k / substeps
            t = t0 + f * dt
            ex = x0 + f * (x1 - x0) - (v[V_X] + v[V_VX] * t)
            ey = y0 + f * (y1 - y0) - (v[V_Y] + v[V_VY] * t)
            along = (ex * v[V_COS] + ey * v[V_SIN] - v[V_C]) / v[V_A]
            across = (-ex * v[V_SIN] + ey * v[V_COS]) / v[V_B]
            q = along * along + across * across
            if q <= 1.0:
                red = True
                pc += p_red * (dt / substeps)
            elif q <= blue2:
                pc += p_blue * (dt / substeps)
            elif q <= green2:
                pc += p_green * (dt / substeps)
    return red, pc


def _q_at(v, x: float, y: float, t: float) -> float:
    """Squared elliptic radius of (x, y) in vessel row v's domain at time t (1 on its edge)."""
    ex = x - (v[V_X] + v[V_VX] * t)
    ey = y - (v[V_Y] + v[V_VY] * t)
    along = (ex * v[V_COS] + ey * v[V_SIN] - v[V_C]) / v[V_A]
    across = (-ex * v[V_SIN] + ey * v[V_COS]) / v[V_B]
    return along * along + across * across


def step_leaves_red(pb: Arrays, x0, y0, x1, y1, t0, dt) -> bool:
    """Escape plans (``I_ESCAPE_OUT``): a step that meets red zones may be taken when it
    ends deeper out of every red zone it starts in and enters no other."""
    substeps = pb.ip[I_SUBSTEPS]
    for v in pb.vessels:
        q0 = _q_at(v, x0, y0, t0)
        if q0 <= 1.0:
            if not _q_at(v, x1, y1, t0 + dt) > q0:
                return False
        else:
            for k in range(1, substeps + 1):
                f = k / substeps
                if _q_at(v, x0 + f * (x1 - x0), y0 + f * (y1 - y0), t0 + f * dt) <= 1.0:
                    return False
    return True


def step_dt(pb: Arrays, d: int, mode: int) -> float:
    """Duration [s] of a step: the stop duration, or the move's length over its speed."""
    if mode == 0:
        return pb.fp[F_STOP_DT]
    return _LEN[d] * pb.res / pb.speeds[mode]


def cost_vector(pb: Arrays, e, t, pici, dteta_deg, stop, dist, viol) -> list[float]:
    """OF = CF (eq. 17, S1 and S2 folded into the weights) + penalty (eq. 20), and its terms
    in the kernels' layout (``usv_planner.cost.C_*``)."""
    w = pb.obj_w
    dteta = dteta_deg / 45.0  # eq. 16
    cost = [0.0] * N_COST
    cost[C_OF] = w[0] * e + w[1] * t + w[2] * pici + w[3] * dteta + w[4] * pici + w[5] * stop
    cost[C_ENERGY] = e
    cost[C_TIME] = t
    cost[C_PICI] = pici
    cost[C_DTETA] = dteta
    cost[C_STOP] = stop
    cost[C_DIST] = dist
    cost[C_FEASIBLE] = 1.0 if viol == 0 else 0.0
    cost[C_VIOL] = float(viol)
    return cost


def evaluate(pb: Arrays, path: Path) -> list[float]:
    """Objective and terms of ``path`` (eq. 4-20); recomputes ``path.times`` from 0.

    Energy: each step's steady power times its duration plus the energy of its speed change
    (eq. 4-9 through the vessel model). Time: arrival time. Sigma P_i C_i: eq. 18. DeltaTeta:
    eq. 16. Stop time: eq. 19. Violations counted: a turn beyond the neighbouring directions,
    a stop that moves, a move along a blocked edge (eq. 11) or not one grid move, a red zone
    (eq. 10), and a last row outside the goal region.
    """
    res = pb.res
    e = pici = dteta = stop = dist = 0.0
    viol = 0
    last_turn = -100
    path.times[0] = 0.0
    for k in range(1, path.n + 1):
        mo = path.modes[k]
        d = path.dirs[k]
        prev_node, prev_dir = path.node[k - 1], path.dirs[k - 1]
        if (d - prev_dir) % 16 not in (0, 1, 15):
            viol += 1
        if d != prev_dir:  # turns closer than turn_spacing steps
            if k - last_turn < pb.ip[I_TURN_SPACING]:
                viol += 1
            last_turn = k
        dt = step_dt(pb, d, mo)
        if mo == 0:
            if path.node[k] != prev_node or d != prev_dir:
                viol += 1
            stop += dt
        else:
            if not pb.free_edge[prev_node][d] or prev_node + pb.offs[d] != path.node[k]:
                viol += 1
            dist += _LEN[d] * res
        e += pb.power_W[mo] * dt + pb.accel_J[path.modes[k - 1]][mo]
        e += pb.turn_J[mo] * _TURN[prev_dir][d]  # #10 item 2: a turn's extra energy
        red, pc = step_zone(pb, pb.px[prev_node], pb.py[prev_node], pb.px[path.node[k]],
                            pb.py[path.node[k]], path.times[k - 1], dt)
        if red and not (pb.ip[I_ESCAPE_OUT] == 1 and step_leaves_red(
                pb, pb.px[prev_node], pb.py[prev_node], pb.px[path.node[k]],
                pb.py[path.node[k]], path.times[k - 1], dt)):
            viol += 1
        pici += pc
        # the islands' zones (#10 item 5)
        pici += (pb.sz_node[prev_node] if mo == 0 else pb.sz_edge[prev_node * 16 + d]) * dt
        dteta += _TURN[prev_dir][d]
        path.times[k] = path.times[k - 1] + dt
    if not pb.goal_mask[path.node[path.n]]:
        viol += 1
    return cost_vector(pb, e, path.times[path.n], pici, dteta, stop, dist, viol)


def _pow(x: float, a: float) -> float:
    """x ** a, skipping the power when a == 1."""
    return x if a == 1.0 else x ** a


def vessel_clearance(pb: Arrays, x: float, y: float, t: float, d_static: float) -> float:
    """Eq. 21's D with the vessels (#10 item 6): the smaller of ``d_static`` and, for each
    vessel predicted at constant velocity to time t, the distance from (x, y) to its domain
    ellipse along the ray from the ellipse's centre (1e-6 inside it)."""
    dmin = d_static
    for v in pb.vessels:
        ci, si = v[V_COS], v[V_SIN]
        ex = x - (v[V_X] + v[V_VX] * t) - v[V_C] * ci
        ey = y - (v[V_Y] + v[V_VY] * t) - v[V_C] * si
        along = (ex * ci + ey * si) / v[V_A]
        across = (-ex * si + ey * ci) / v[V_B]
        q = math.sqrt(along * along + across * across)
        dv = 1e-6 if q <= 1.0 else math.sqrt(ex * ex + ey * ey) * (1.0 - 1.0 / q)
        if dv < dmin:
            dmin = dv
    return dmin


def _write_result(best, best_vec, st, stats, best_node, best_dirs, best_modes, best_times,
                  best_cost) -> int:
    """Write the kernels' outputs in place: counters, best path and its cost; returns the
    best path's last row index, -1 when none was feasible."""
    stats[:] = st
    best_cost[C_OF] = math.inf
    if best is None:
        return -1
    best.write(best_node, best_dirs, best_modes, best_times)
    best_cost[:] = best_vec
    return best.n
