"""Slow, obvious, pure-Python reference of the optimizers' kernels (:mod:`usv_planner._kernels`).

Same algorithms, same random stream consumed in the same order, same floating-point formulas
and summation order, so that a run with the same seed and inputs gives the same best path and
the same objective bit for bit. ``plan(..., backend='python')`` calls :func:`run_colony` and
:func:`run_pso` here with exactly the kernels' signatures: the same arguments, the same output
arrays modified in place, the last row index of the best path returned.

Written for reading, not for speed: plain Python floats, ints and lists; numpy is only read on
the way in and written on the way out. A path is a :class:`Path` of four growing lists (node,
direction, speed mode, arrival time), row 0 being the start.

The paper: ACO (§4.1, eq. 1-3), the objective (§4.2-4.8, eq. 4-20), ACOLS Out Teta (§5.1,
eq. 21) and Curve Path (§5.2, eq. 22-23); SPEC §5 gives our readings where it is unclear.

Two points where "the same formula" needs care, because numba and CPython differ:

* ``math.hypot``: numba calls the C library's ``hypot``; CPython (3.8+) has its own
  algorithm, which differs in the last bit for about 0.6 % of arguments. :func:`hypot` here
  calls the C library's too.
* ``x ** 2``: numba multiplies (``x * x``); CPython calls ``pow(x, 2.0)``, which is not always
  the correctly rounded square. Squares are written ``x * x`` here.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from dataclasses import dataclass, field

import numpy as np

from ._kernels import (ACO, F_ALPHA, F_BETA0, F_BETA1, F_BETA_LS, F_BLUE2, F_EVAP,
                       F_GOAL_X, F_GOAL_Y, F_GREEN2, F_PSO_C1, F_PSO_C2, F_PSO_W, F_Q, F_RES,
                       F_STOP_DT, F_TAU_MIN, F_XMAX, F_XMIN, F_YMAX, F_YMIN, I_ELITIST, I_HEUR,
                       I_MAX_STEPS, I_MAX_STOPS, I_NBEST, I_NDEP, I_NQ, I_NX, I_NY, I_POP,
                       I_PSO_K, I_START, I_START_DIR, I_START_MODE, I_SUBSTEPS, I_TURN_SPACING,
                       I_DEP_ROWS, I_LS_VESSELS, I_ESCAPE_OUT, F_ALPHA_LS, OC, OUT_TETA,
                       RULE_ACO, RULE_CURVE, RULE_OUT_TETA)
from .cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME, C_VIOL,
                   N_COST, V_A, V_B, V_C, V_COS, V_SIN, V_VX, V_VY, V_X, V_Y)
from .grid import DIR_ANGLE, DIR_LEN, DIRS

__all__ = ['Rng', 'Path', 'run_colony', 'run_pso', 'construct', 'evaluate', 'step_zone',
           'local_out_teta', 'local_curve', 'curve_runs', 'out_teta_p1', 'trace_waypoints',
           'speed_eta_pow']

_MASK64 = 0xFFFFFFFFFFFFFFFF
_RAD2DEG = 180.0 / math.pi
#: (dx, dy) [cells], heading [rad] and length [cells] of the 16 grid moves (SPEC §5).
_DXY = [(int(dx), int(dy)) for dx, dy in DIRS]
_ANGLE = [float(a) for a in DIR_ANGLE]
_LEN = [float(v) for v in DIR_LEN]
#: Step-length class of each direction: 0 cardinal, 1 diagonal, 2 knight.
_LEN_CLASS = [0 if dx == 0 or dy == 0 else (1 if abs(dx) == abs(dy) else 2) for dx, dy in _DXY]


def _turn_deg(d0: int, d1: int) -> float:
    """|theta_1 - theta_0| [deg] between two grid directions, wrapped to [0, 180] (eq. 16)."""
    return abs((math.degrees(_ANGLE[d1] - _ANGLE[d0]) + 180.0) % 360.0 - 180.0)


_TURN = [[_turn_deg(i, j) for j in range(16)] for i in range(16)]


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


class Rng:
    """xorshift64* (Marsaglia 2003, Vigna 2016), the kernels' random stream, with 64-bit masks.

    ``uniform()`` gives ``(x * 0x2545F4914F6CDD1D mod 2**64) >> 11`` over 2**53, in [0, 1).
    """

    def __init__(self, state: int):
        self.x = int(state) & _MASK64

    def uniform(self) -> float:
        x = self.x
        x ^= x >> 12
        x ^= (x << 25) & _MASK64
        x ^= x >> 27
        self.x = x
        return float(((x * 0x2545F4914F6CDD1D) & _MASK64) >> 11) / 9007199254740992.0

    def integer(self, n: int) -> int:
        """Uniform integer in [0, n)."""
        return min(int(self.uniform() * n), n - 1)


def roulette(weights: list[float], rng: Rng) -> int:
    """Index i drawn with probability weights[i] / sum(weights) (the rule of eq. 3 and 21);
    -1 when every weight is zero. One uniform number is drawn unless all weights are zero."""
    total = 0.0
    for w in weights:
        total += w
    if not total > 0.0:
        return -1
    r = rng.uniform() * total
    acc = 0.0
    last = -1
    for i, w in enumerate(weights):
        if w > 0.0:
            acc += w
            last = i
            if r < acc:
                return i
    return last  # r == total after rounding


@dataclass
class Arrays:
    """The kernels' problem tuple ``P`` as Python lists (see ``usv_planner.problem.Problem.kernel_args``)."""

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


# ---------------------------------------------------------------------------------- the cost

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


# ------------------------------------------------------------------------- ant construction

def viable_states(free_edge, offs, goal_mask) -> list[bool]:
    """Whether state ``node * 16 + d`` (at ``node``, arrived along direction ``d``) can reach
    the goal region through free edges under the yaw limit (each move's direction the
    previous one or an angular neighbour), vessels ignored. A fixed point: goal states are
    viable; a state is viable when one of its three allowed moves leads to a viable state.
    """
    free_edge = np.asarray(free_edge).tolist()
    offs = [int(o) for o in offs]
    goal = np.asarray(goal_mask).tolist()
    n = len(free_edge)
    viable = [bool(goal[s // 16]) for s in range(16 * n)]
    changed = True
    while changed:
        changed = False
        for s in range(16 * n):
            if viable[s]:
                continue
            node, d0 = divmod(s, 16)
            for dd in (-1, 0, 1):
                d = (d0 + dd) % 16
                if free_edge[node][d] and viable[(node + offs[d]) * 16 + d]:
                    viable[s] = changed = True
                    break
    return viable


def speed_eta_pow(pb: Arrays, beta: float) -> list:
    """Speed heuristic ``[current mode][next mode][length class]`` = prior * (1 / c) ** beta,
    c being what the step adds to the objective: weighted energy (steady power over the step
    plus the energy of the speed change), weighted time, and for a stop its penalty (eq. 19-20).
    Length classes: cardinal, diagonal, knight step (res, res sqrt 2, res sqrt 5)."""
    fp = pb.fp
    w = pb.obj_w
    res = fp[F_RES]
    lens = (res, res * math.sqrt(2.0), res * math.sqrt(5.0))
    table = [[[0.0] * 3 for _ in range(4)] for _ in range(4)]
    for cm in range(4):
        for mo in range(4):
            for lc in range(3):
                if mo == 0:
                    dt = fp[F_STOP_DT]
                    c = w[5] * dt
                else:
                    dt = lens[lc] / pb.speeds[mo]
                    c = 0.0
                c += w[0] * (pb.power_W[mo] * dt + pb.accel_J[cm][mo]) + w[1] * dt
                table[cm][mo][lc] = pb.prior[mo] * (1.0 / c) ** beta if c > 0.0 else pb.prior[mo]
    return table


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


def _attraction(pb: Arrays, tau, beta, rule, cur, nxt, d, target_xy, t_cur=0.0) -> float:
    """The node part of the transition weight of moving cur -> nxt along d (or stopping at
    cur: nxt == cur, d == -1).

    ACO (eq. 3): tau(nxt)^alpha eta^beta. Out Teta (eq. 21): D(nxt)^alpha_LS eta^beta_LS,
    D the clearance to the nearest static obstacle (the problem's ``clear`` holds
    D^alpha_LS already). Curve Path (eq. 22-23): the ACO rule with
    eta = 1 / (distance to the target + res). For the default ``progress`` heuristic,
    eta = 1 / (the move's detour + res / 2), the detour being its length minus the geodesic
    distance to the goal it gains (``log_move`` = log of that eta, precomputed by the
    problem: exp(beta log eta) is not bitwise eta ** beta), and for a stop
    eta = 1 / (stop duration * 5 m/s + res / 2); otherwise eta = 1 / (distance to the goal + res)
    (``log_eta``, ``eta_ls``).
    """
    fp = pb.fp
    res = fp[F_RES]
    progress = pb.ip[I_HEUR] == 1
    stop_eta = 1.0 / (fp[F_STOP_DT] * pb.speeds[2] + 0.5 * res)
    stopping = d < 0
    if rule == RULE_ACO:
        if not progress:
            eb = math.exp(beta * pb.log_eta[nxt])
        elif stopping:
            eb = stop_eta ** beta
        else:
            eb = math.exp(beta * pb.log_move[cur * 16 + d])
        return _pow(tau[nxt], fp[F_ALPHA]) * eb
    if rule == RULE_OUT_TETA:
        beta_ls = fp[F_BETA_LS]
        if not progress:
            eb = pb.eta_ls[nxt]
        elif stopping:
            eb = stop_eta ** beta_ls
        else:
            eb = math.exp(beta_ls * pb.log_move[cur * 16 + d])
        dn = pb.clear[nxt]
        if pb.ip[I_LS_VESSELS] == 1 and pb.vessels:
            t = t_cur + (fp[F_STOP_DT] if stopping else _LEN[d] * res / pb.speeds[2])
            dv = vessel_clearance(pb, pb.px[nxt], pb.py[nxt], t, math.inf)
            dv = _pow(dv, fp[F_ALPHA_LS])
            if dv < dn:
                dn = dv
        return dn * eb
    tx, ty = target_xy
    return _pow(tau[nxt], fp[F_ALPHA]) * (hypot(pb.px[nxt] - tx, pb.py[nxt] - ty) + res) ** -beta


def construct(pb: Arrays, tau, tau_v, beta, rule, target, path: Path, limit: int, rng: Rng,
              sp_pow) -> tuple[int, list[float] | None]:
    """Extend ``path`` (rows 0..k0 given) step by step to the goal region, or to the node
    ``target`` when ``target >= 0``; returns ``(last row, cost)``, last row -1 when the ant
    dead-ends or reaches row ``limit`` first.

    At each row the candidates are: the current direction and its two angular neighbours
    (the yaw limit, SPEC §5) along free edges (eq. 11) to unvisited nodes from which the goal
    can still be reached under the yaw limit (:func:`viable_states`), each at speed
    modes 1..3, plus a stop (mode 0) while fewer than ``max_stop_steps`` stops in a row.
    Under the Curve rule a turn is allowed only 3 rows after the last one (max theta_i <=
    22.5 deg). A candidate's weight is its node attraction (:func:`_attraction`) times
    tau_v(cur, mode)^alpha times the speed heuristic; one is drawn by roulette, and redrawn
    without it while its step enters a red zone (eq. 10).

    ``cost`` is the path's objective, accumulated step by step as :func:`evaluate` does, when
    the path started at row 0 and reached the goal; otherwise None.
    """
    fp = pb.fp
    res = fp[F_RES]
    alpha = fp[F_ALPHA]
    k0 = path.n
    target_xy = (pb.px[max(target, 0)], pb.py[max(target, 0)])
    visited = set(path.node)
    stops = 0
    j = k0
    while j > 0 and path.modes[j] == 0:
        stops += 1
        j -= 1
    last_turn = -100
    for j in range(1, k0 + 1):
        if path.dirs[j] != path.dirs[j - 1]:
            last_turn = j
    # Turns at least turn_spacing steps apart; three for Curve Path's rebuild (eq. 22-23).
    spacing = pb.ip[I_TURN_SPACING]
    if rule == RULE_CURVE:
        spacing = max(spacing, 3)
    e = pici = dteta = stop = dist = 0.0
    k = k0
    while True:
        cur = path.node[k]
        if target >= 0:
            if cur == target:
                return k, None
        elif pb.goal_mask[cur]:
            if k0 == 0:
                return k, cost_vector(pb, e, path.times[k], pici, dteta, stop, dist, 0)
            return k, None
        if k >= limit:
            return -1, None
        d0 = path.dirs[k]
        cm = path.modes[k]
        cand = []  # (node, direction, mode)
        weights = []
        for dd in (-1, 0, 1):
            d = (d0 + dd) % 16
            if not pb.free_edge[cur][d]:
                continue
            if dd != 0 and k + 1 - last_turn < spacing:
                continue
            nxt = cur + pb.offs[d]
            if nxt in visited or not pb.viable[nxt * 16 + d]:
                continue
            base = _attraction(pb, tau, beta, rule, cur, nxt, d, target_xy, path.times[k])
            for mo in (1, 2, 3):
                cand.append((nxt, d, mo))
                weights.append(base * _pow(tau_v[cur][mo], alpha) * sp_pow[cm][mo][_LEN_CLASS[d]])
        if stops < pb.ip[I_MAX_STOPS]:
            base = _attraction(pb, tau, beta, rule, cur, cur, -1, target_xy, path.times[k])
            cand.append((cur, d0, 0))
            weights.append(base * _pow(tau_v[cur][0], alpha) * sp_pow[cm][0][0])
        while True:
            c = roulette(weights, rng)
            if c < 0:
                return -1, None
            nxt, d, mo = cand[c]
            dt = step_dt(pb, d, mo)
            red, pc = step_zone(pb, pb.px[cur], pb.py[cur], pb.px[nxt], pb.py[nxt],
                                path.times[k], dt)
            if not red or (pb.ip[I_ESCAPE_OUT] == 1 and step_leaves_red(
                    pb, pb.px[cur], pb.py[cur], pb.px[nxt], pb.py[nxt], path.times[k], dt)):
                break
            weights[c] = 0.0
        e += pb.power_W[mo] * dt + pb.accel_J[cm][mo]
        e += pb.turn_J[mo] * _TURN[d0][d]
        pici += pc
        pici += (pb.sz_node[cur] if mo == 0 else pb.sz_edge[cur * 16 + d]) * dt
        dteta += _TURN[d0][d]
        if mo == 0:
            stop += dt
            stops += 1
        else:
            dist += _LEN[d] * res
            stops = 0
        path.append(nxt, d, mo, path.times[k] + dt)
        k += 1
        visited.add(nxt)
        if d != d0:
            last_turn = k


# ---------------------------------------------------------------------------- local search

def out_teta_p1(dirs: list[int], n: int, rng: Rng) -> int:
    """p1 of Out Teta (§5.1): a window of random length Delta X = 2 + U{0..max(1, n//2 - 1) - 1}
    steps slides over the path; p1 is the start of the (first) window whose total heading
    change is largest. Paths shorter than 3 steps restart from row 0 (no draw).

    A window's total counts its turns as 18.43 deg (turns below 20 deg) or 26.57 deg (the
    others): on a path within the yaw limit those are the only turns, and counting them makes
    the totals exact (as the kernel does), so that ties are ties.
    """
    if n < 3:
        return 0
    width = min(2 + rng.integer(max(1, n // 2 - 1)), n)
    small, large = _TURN[1][2], _TURN[0][1]
    best, p1 = -1.0, 0
    for s in range(n - width + 1):
        turns = [_TURN[dirs[i - 1]][dirs[i]] for i in range(s + 1, s + width + 1)]
        n_small = sum(1 for t in turns if 0.0 < t < 20.0)
        n_large = sum(1 for t in turns if t >= 20.0)
        tot = n_small * small + n_large * large
        if tot > best:
            best, p1 = tot, s
    return p1


def curve_runs(dirs: list[int], n: int) -> list[tuple[int, int]]:
    """Runs (first, last row) of convex/concave points (eq. 22-23): row i is one when
    |mean(theta_{i+1..i+3}) - mean(theta_{i-2..i})| >= 22.5 deg, theta unwrapped along the
    path [deg]; rows 3..n-3 are tested."""
    theta = [_ANGLE[dirs[0]] * _RAD2DEG]
    for i in range(1, n + 1):
        d = (_ANGLE[dirs[i]] - _ANGLE[dirs[i - 1]]) * _RAD2DEG
        theta.append(theta[i - 1] + ((d + 180.0) % 360.0 - 180.0))
    runs: list[list[int]] = []
    inside = False
    for i in range(3, n - 2):
        after = (theta[i + 1] + theta[i + 2] + theta[i + 3]) / 3.0
        before = (theta[i] + theta[i - 1] + theta[i - 2]) / 3.0
        convex = abs(after - before) >= 22.5 - 1e-9
        if convex and not inside:
            runs.append([i, i])
        elif convex:
            runs[-1][1] = i
        inside = convex
    return [(a, b) for a, b in runs]


def local_out_teta(pb: Arrays, tau, tau_v, beta, src: Path, rng: Rng, sp_pow):
    """ACOLS Out Teta neighbour (§5.1): keep rows 0..p1 of ``src``, rebuild p1 -> goal with the
    Out Teta rule (eq. 21), within the source's neighbourhood: at most 10 rows more than it.
    Returns ``(path, last row or -1)``."""
    n = src.n
    p1 = out_teta_p1(src.dirs, n, rng)
    path = src.rows(p1)
    limit = min(pb.ip[I_MAX_STEPS], n + 10)
    k, _ = construct(pb, tau, tau_v, beta, RULE_OUT_TETA, -1, path, limit, rng, sp_pow)
    return path, k


def local_curve(pb: Arrays, tau, tau_v, beta, src: Path, rng: Rng, sp_pow):
    """ACOLS Curve Path neighbour (§5.2): pick one run of convex/concave points at random,
    p1 = 2 rows before it, p2 = 3 rows after; rebuild p1 -> node(p2) with the ACO rule under
    the curvature limit (Curve rule), then keep rows p2+1..n of ``src`` if the turn into them
    is allowed. Returns ``(path, last row)``, last row -1 when the rebuild failed and -2 when
    ``src`` has no curve (no random draw then). The kept rows' times are left NaN: the
    caller evaluates the new path, which recomputes them."""
    n = src.n
    runs = curve_runs(src.dirs, n)
    if not runs:
        return None, -2
    first, last = runs[rng.integer(len(runs))]
    p1 = max(0, first - 2)
    p2 = min(n, last + 3)
    path = src.rows(p1)
    limit = min(pb.ip[I_MAX_STEPS] - (n - p2), p1 + 3 * (p2 - p1) + 6)
    k, _ = construct(pb, tau, tau_v, beta, RULE_CURVE, src.node[p2], path, limit, rng, sp_pow)
    if k < 0:
        return path, -1
    if p2 < n and (src.dirs[p2 + 1] - path.dirs[k]) % 16 not in (0, 1, 15):
        return path, -1
    for j in range(p2 + 1, n + 1):
        path.append(src.node[j], src.dirs[j], src.modes[j], math.nan)
    return path, path.n


# -------------------------------------------------------------------------------- the colony

def _of(cost) -> float:
    """Objective of an ant; an ant without a feasible path (None) ranks after every other."""
    return math.inf if cost is None else cost[C_OF]


def run_colony(P, variant, iterations, state, tau, tau_v, init_node, init_dirs, init_modes,
               init_n, best_node, best_dirs, best_modes, best_times, best_cost, conv, stats):
    """ACO (§4.1) and ACOLS (§5), variants ACO / OUT_TETA / CURVE_PATH / OC; the kernel's
    signature and outputs (``tau``, ``tau_v``, ``best_*``, ``conv``, ``stats``, ``state``
    modified in place); returns the best path's last row index, -1 when none is feasible.

    Each iteration, with beta rising linearly from beta0 to beta1:

    1. ``pop - n_q * n_best`` ants (all ``pop`` for ACO) build paths from the start (eq. 3).
    2. ACOLS: each of the ``n_q`` best of them (or, when it is infeasible, the best path so
       far; or, with neither, a fresh ant) gets ``n_best`` neighbours by local search:
       Out Teta, Curve Path (a fresh ant when the path has no curve), or O/C (Out Teta, then
       Curve Path on its result, keeping the Out Teta path when that fails). Neighbours are
       scored by :func:`evaluate`.
    3. Evaporation on every point and speed mode, floored at tau_min (eq. 1); the
       ``n_deposit`` best feasible ants deposit Q/j on their points and on the speed mode
       taken from each point (eq. 2); with ``elitist``, the best path so far deposits Q.
    4. The iteration's best ant replaces the best so far when its objective is lower.
    """
    pb = Arrays.from_kernel_args(P)
    ip, fp = pb.ip, pb.fp
    rng = Rng(int(state[0]))
    pop = ip[I_POP]
    S = ip[I_MAX_STEPS]
    n_nodes = ip[I_NX] * ip[I_NY]
    keep = 1.0 - fp[F_EVAP]
    tau_min = fp[F_TAU_MIN]
    q_dep = fp[F_Q]
    T = [float(v) for v in tau]
    Tv = [[float(v) for v in row] for row in tau_v]
    st = [int(v) for v in stats]

    best: Path | None = None
    best_vec = [float(v) for v in best_cost]
    best_vec[C_OF] = math.inf
    if init_n > 0:
        init = Path.from_arrays(init_node, init_dirs, init_modes, [0.0] * (init_n + 1), init_n)
        cost = evaluate(pb, init)
        if cost[C_FEASIBLE] > 0.0:
            best, best_vec = init, cost

    n_local = ip[I_NQ] * ip[I_NBEST] if variant != ACO else 0
    n_global = pop - n_local
    for it in range(iterations):
        beta = fp[F_BETA0] + (fp[F_BETA1] - fp[F_BETA0]) * it / max(1, iterations - 1)
        sp_pow = speed_eta_pow(pb, beta)
        paths: list[Path | None] = [None] * pop
        costs: list[list[float] | None] = [None] * pop

        def fresh_ant() -> tuple[Path | None, list[float] | None]:
            path = Path.start(pb)
            k, cost = construct(pb, T, Tv, beta, RULE_ACO, -1, path, S, rng, sp_pow)
            return (path, cost) if k >= 0 else (None, None)

        for a in range(n_global):
            paths[a], costs[a] = fresh_ant()
            st[0] += 1
            if costs[a] is None or costs[a][C_FEASIBLE] == 0.0:
                st[1] += 1

        if n_local > 0:
            ranked = sorted(range(n_global), key=lambda i: _of(costs[i]))  # stable
            for qi in range(ip[I_NQ]):
                src = None
                if qi < n_global and costs[ranked[qi]] is not None:
                    src = paths[ranked[qi]]
                if src is None:
                    src = best
                for b in range(ip[I_NBEST]):
                    a = n_global + qi * ip[I_NBEST] + b
                    st[0] += 1
                    path, k = None, -1
                    if src is not None:
                        st[2] += 1
                        if variant in (OUT_TETA, OC):
                            path, k = local_out_teta(pb, T, Tv, beta, src, rng, sp_pow)
                            if variant == OC and k >= 0:
                                evaluate(pb, path)  # times of the Out Teta path
                                curved, k2 = local_curve(pb, T, Tv, beta, path, rng, sp_pow)
                                if k2 >= 0:
                                    path, k = curved, k2
                        else:
                            path, k = local_curve(pb, T, Tv, beta, src, rng, sp_pow)
                    if k == -2 or src is None:
                        path = Path.start(pb)
                        k, _ = construct(pb, T, Tv, beta, RULE_ACO, -1, path, S, rng, sp_pow)
                    if k >= 0:
                        cost = evaluate(pb, path)
                        if cost[C_FEASIBLE] > 0.0:
                            paths[a], costs[a] = path, cost
                    if costs[a] is None:
                        st[1] += 1

        ranked = sorted(range(pop), key=lambda i: _of(costs[i]))  # stable, as mergesort
        if n_local > 0 and ranked[0] >= n_global and costs[ranked[0]] is not None:
            st[3] += 1
        for i in range(n_nodes):  # eq. 1
            v = T[i] * keep
            T[i] = v if v > tau_min else tau_min
            for mo in range(4):
                v = Tv[i][mo] * keep
                Tv[i][mo] = v if v > tau_min else tau_min
        for j in range(min(ip[I_NDEP], pop)):  # eq. 2
            a = ranked[j]
            if costs[a] is None:
                break
            _deposit(T, Tv, paths[a], q_dep / (j + 1), ip[I_DEP_ROWS] == 1)
        if ip[I_ELITIST] > 0 and best is not None:
            _deposit(T, Tv, best, q_dep, ip[I_DEP_ROWS] == 1)
        a = ranked[0]
        if costs[a] is not None and costs[a][C_OF] < best_vec[C_OF]:
            best, best_vec = paths[a], costs[a]
        conv[it] = best_vec[C_OF]

    tau[:] = T
    tau_v[:] = Tv
    return _write_result(best, best_vec, st, rng, state, stats, best_node, best_dirs, best_modes,
                         best_times, best_cost)


def _write_result(best, best_vec, st, rng, state, stats, best_node, best_dirs, best_modes,
                  best_times, best_cost) -> int:
    """Write the kernels' outputs in place: counters, random state, best path and its cost;
    returns the best path's last row index, -1 when none was feasible."""
    stats[:] = st
    state[0] = np.uint64(rng.x)
    best_cost[C_OF] = math.inf
    if best is None:
        return -1
    best.write(best_node, best_dirs, best_modes, best_times)
    best_cost[:] = best_vec
    return best.n


def _deposit(T, Tv, path: Path, amount: float, per_row: bool) -> None:
    """Eq. 2: ``amount`` on each point of the path, and on each (point, speed mode taken from
    it), once (a stop's repeated rows deposit once); with ``per_row`` once per row."""
    seen = set()
    for k in range(path.n + 1):
        if per_row or path.node[k] not in seen:
            seen.add(path.node[k])
            T[path.node[k]] += amount
    seen = set()
    for k in range(1, path.n + 1):
        pv = (path.node[k - 1], path.modes[k])
        if per_row or pv not in seen:
            seen.add(pv)
            Tv[path.node[k - 1]][path.modes[k]] += amount


# ---------------------------------------------------------------------------------------- PSO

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
    rng = Rng(int(state[0]))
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
    for _ in range(npart):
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
    return _write_result(best, best_vec, st, rng, state, stats, best_node, best_dirs, best_modes,
                         best_times, best_cost)
