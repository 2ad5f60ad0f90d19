"""Numba kernels of the optimizers: ant construction, path evaluation, ACO/ACOLS and PSO loops.

Private: kernels take only arrays, scalars and a tuple of the problem's arrays (``P``, built
by :func:`usv_planner.problem.Problem.kernel_args`); the typed wrappers in
:mod:`usv_planner.optimizers` validate input and allocate output. The random stream is a
xorshift64* generator whose state (a ``uint64[1]`` array) is passed in, never global, so that
:mod:`usv_planner.reference` reproduces it exactly.

Path storage: ``node[k]``, ``dirs[k]``, ``modes[k]``, ``times[k]`` for rows ``k = 0..n``; row
0 is the start. A stop step (mode 0) keeps node and direction.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py._jit import njit, njit_inner
from .cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME,
                   C_VIOL, N_COST, step_zone)
from usv_interfaces_py.domain import V_A, V_B, V_C, V_COS, V_SIN, V_VX, V_VY, V_X, V_Y
from .grid import DIR_ANGLE, DIR_LEN, DIRS

# The kernels' argument tuple P (Problem.kernel_args), by position.
(A_FREE_EDGE, A_CLEAR, A_LOG_ETA, A_GOAL_MASK, A_VESSELS, A_ZONE_P, A_SPEEDS,
 A_POWER_W, A_ACCEL_J, A_OBJ_W, A_PRIOR, A_IP, A_FP, A_ETA_LS,
 A_HDIST, A_PX, A_PY, A_OFFSETS, A_LOG_MOVE, A_VIABLE, A_TURN_J, A_SZ_EDGE,
 A_SZ_NODE) = range(23)
N_ARGS = 23

# Integer parameters (P[A_IP]) and float parameters (P[A_FP]) layout.
I_NX, I_NY, I_START, I_START_DIR, I_START_MODE, I_MAX_STEPS, I_SUBSTEPS, I_MAX_STOPS, \
    I_POP, I_NDEP, I_NQ, I_NBEST, I_PSO_K, I_ELITIST, I_HEUR, I_TURN_SPACING, I_DEP_ROWS, \
    I_LS_VESSELS, I_ESCAPE_OUT = range(19)
N_IP = 19
F_XMIN, F_YMIN, F_RES, F_STOP_DT, F_ALPHA, F_BETA0, F_BETA1, F_EVAP, F_Q, F_TAU0, F_TAU_MIN, \
    F_ALPHA_LS, F_BETA_LS, F_BLUE2, F_GREEN2, F_GOAL_X, F_GOAL_Y, F_PSO_W, F_PSO_C1, \
    F_PSO_C2, F_XMAX, F_YMAX = range(22)
N_FP = 22

# Optimizer variants of run_colony.
ACO, OUT_TETA, CURVE_PATH, OC = 0, 1, 2, 3
# Transition rules of construct. A Python int passed as a constant makes numba compile the
# callee for that value: construct is compiled for RULE_ACO (the colony's hot path) and once
# for both local-search rules (numpy ints are typed int64, not as their value).
RULE_ACO, RULE_OUT_TETA, RULE_CURVE = 0, np.int64(1), np.int64(2)

_DIRS = DIRS.copy()
_DIR_ANGLE = DIR_ANGLE.copy()
_DIR_LEN = DIR_LEN.copy()
#: Step-length class of each direction: 0 cardinal, 1 diagonal, 2 knight.
_DIR_CLASS = np.array([0 if d % 4 == 0 else (1 if d % 2 == 0 else 2) for d in range(16)],
                      dtype=np.int64)
#: |heading change| [deg] from direction d0 to d1, wrapped to [0, 180]: ``_TURN_DEG[d0, d1]``.
_TURN_DEG = np.array([[abs((math.degrees(DIR_ANGLE[j] - DIR_ANGLE[i]) + 180.0) % 360.0 - 180.0)
                       for j in range(16)] for i in range(16)])
#: One direction of each step-length class (every direction of a class has its _DIR_LEN).
_CLASS_DIR = np.array([0, 2, 1], dtype=np.int64)
assert all(_DIR_LEN[d] == _DIR_LEN[_CLASS_DIR[_DIR_CLASS[d]]] for d in range(16))
_TURN_SMALL = float(_TURN_DEG[1, 2])  # 18.43 degrees
_TURN_LARGE = float(_TURN_DEG[0, 1])  # 26.57 degrees
_U64_MASK_SHIFT_A = np.uint64(12)
_U64_MASK_SHIFT_B = np.uint64(25)
_U64_MASK_SHIFT_C = np.uint64(27)
_U64_MULT = np.uint64(0x2545F4914F6CDD1D)
_U64_11 = np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0
_RAD2DEG = 180.0 / math.pi


@njit
def rng_uniform(state):
    """Next uniform double in [0, 1) of the xorshift64* stream held in ``state[0]``."""
    x = state[0]
    x ^= x >> _U64_MASK_SHIFT_A
    x ^= x << _U64_MASK_SHIFT_B
    x ^= x >> _U64_MASK_SHIFT_C
    state[0] = x
    return float((x * _U64_MULT) >> _U64_11) * _INV_2_53


@njit
def rng_int(state, n):
    """Uniform integer in [0, n)."""
    k = int(rng_uniform(state) * n)
    return k if k < n else n - 1


@njit
def roulette(w, m, state):
    """Index drawn with probability w[i] / sum(w[:m]); -1 when every weight is zero."""
    total = 0.0
    for i in range(m):
        total += w[i]
    if not total > 0.0:
        return -1
    r = rng_uniform(state) * total
    acc = 0.0
    last = -1
    for i in range(m):
        if w[i] > 0.0:
            acc += w[i]
            last = i
            if r < acc:
                return i
    return last


@njit_inner
def eta_pow_at(node, eta_pow, eta_stamp, log_eta, beta, it):
    """eta(node)**beta for this iteration, computed once per node and iteration (eq. 3)."""
    if eta_stamp[node] != it:
        eta_stamp[node] = it
        eta_pow[node] = math.exp(beta * log_eta[node])
    return eta_pow[node]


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
def move_codes(free_edge, offs, viable, log_move, codes, values, cap):
    """A code for every move ``s = node * 16 + d`` (``progress`` heuristic): ``codes[s]`` is 0
    when the edge is not free or leads to a state that cannot reach the goal
    (:func:`viable_states`), else 1 + the index in ``values`` of its log eta, ``log_move[s]``,
    among the distinct values of the moves (bit for bit). Returns their number, or 0
    (``codes`` all -1) when there are more than ``cap``.

    There are few (about 1,300 among 150,000 moves on workspace 1), so eta**beta of every move
    takes a few exp() per iteration instead of one per candidate, and one small code tells
    construct what free_edge and viable would. One pass, hashing the bits (open addressing
    in a table of at least 2 * cap slots): about 0.5 ms on workspace 1.
    """
    bits = log_move.view(np.int64)
    size = 16
    while size < 2 * cap:
        size *= 2
    mask = size - 1
    keys = np.empty(size, dtype=np.int64)
    slot = np.full(size, -1, dtype=np.int64)
    n = 0
    for s in range(bits.shape[0]):
        node = s // 16
        d = s % 16
        if not (free_edge[node, d] and viable[(node + offs[d]) * 16 + d]):
            codes[s] = 0
            continue
        b = bits[s]
        h = (b ^ (b >> 21) ^ (b >> 42)) & mask
        while slot[h] >= 0 and keys[h] != b:
            h = (h + 1) & mask
        if slot[h] < 0:
            if n == cap:
                codes[:] = -1
                return 0
            slot[h] = n
            keys[h] = b
            values[n] = log_move[s]
            n += 1
        codes[s] = slot[h] + 1
    return n


@njit
def speed_eta_pow(P, beta, sp_pow):
    """Speed heuristic ``prior[mo] * (1 / c)**beta`` for every (current mode, next mode, step
    length class), where ``c`` is what the step adds to the objective: energy (the mode's
    steady power over the step plus the energy of speeding up, eq. 4-9 and 17), time and, for
    a stop, the stop penalty (eq. 19-20). Classes: cardinal, diagonal, knight step."""
    speeds = P[A_SPEEDS]
    power_W = P[A_POWER_W]
    accel_J = P[A_ACCEL_J]
    obj_w = P[A_OBJ_W]
    prior = P[A_PRIOR]
    fp = P[A_FP]
    res = fp[F_RES]
    lens = (res, res * math.sqrt(2.0), res * math.sqrt(5.0))
    for cm in range(4):
        for mo in range(4):
            for lc in range(3):
                if mo == 0:
                    dt = fp[F_STOP_DT]
                    c = obj_w[5] * dt
                else:
                    dt = lens[lc] / speeds[mo]
                    c = 0.0
                c += obj_w[0] * (power_W[mo] * dt + accel_J[cm, mo]) + obj_w[1] * dt
                sp_pow[cm, mo, lc] = prior[mo] * (1.0 / c) ** beta if c > 0.0 else prior[mo]


@njit
def viable_states(free_edge, offs, goal_mask):
    """Which (node, heading) states can still reach the goal under the turn limit.

    State ``node * 16 + d`` is a USV at ``node`` having arrived with direction ``d``; it is
    viable when the goal region is reachable from it through free edges with at most one
    direction step per move, ignoring vessels (a backward breadth-first search from the goal
    states). Ants never move into a non-viable state, so static dead ends (a bay the turn
    limit cannot leave) cost no ants.
    """
    n_nodes = free_edge.shape[0]
    viable = np.zeros(n_nodes * 16, dtype=np.bool_)
    queue = np.empty(n_nodes * 16, dtype=np.int64)
    head = 0
    tail = 0
    for node in range(n_nodes):
        if goal_mask[node]:
            for d in range(16):
                viable[node * 16 + d] = True
                queue[tail] = node * 16 + d
                tail += 1
    while head < tail:
        s = queue[head]
        head += 1
        node = s // 16
        d1 = s % 16
        prev = node - offs[d1]
        if prev < 0 or prev >= n_nodes or not free_edge[prev, d1]:
            continue
        for dd in range(-1, 2):
            d0 = (d1 - dd) & 15
            p = prev * 16 + d0
            if not viable[p]:
                viable[p] = True
                queue[tail] = p
                tail += 1
    return viable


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


@njit_inner
def construct(P, tau, tau_v, eta_pow, eta_stamp, it, beta, rule, target, k0, limit, node, dirs,
              modes, times, visited, vstamp, state, sp_pow, cost):
    """Build an ant's path from row ``k0`` (rows 0..k0 are given) to the goal or ``target``.

    ``tau`` and ``tau_v`` hold tau**alpha (pheromone raised to alpha, refreshed by the colony
    after every update) and ``P``'s clearance holds D**alpha_LS, so that no power is taken
    per candidate.

    ``rule`` selects the transition probability: ACO's tau^alpha eta^beta (eq. 3), Out
    Teta's D^alpha_LS eta^beta_LS (eq. 21), or Curve Path's ACO rule toward ``target`` with at
    most one turn in any three steps (our reading of max theta_i <= 22.5, eq. 22-23). Turns are
    at least ``turn_spacing`` steps apart (1 = the paper: a turn may follow every step). Moves obey
    the turn limit and the static obstacles, never enter a state that cannot reach the goal
    (:func:`viable_states`), never revisit a node, and are rejected when a
    vessel's red zone covers them at the time the USV would be there. The speed mode of each
    step is drawn with it, weighted by the speed pheromone at the node and by ``sp_pow``, the
    speed heuristic (:func:`speed_eta_pow`).

    With the ``progress`` heuristic, when ``eta_stamp`` holds the moves' codes (see
    :func:`move_codes` and :func:`run_colony`; otherwise it is all -1), ``eta_pow[2 * code]``
    holds the move's eta**beta for this iteration and ``eta_pow[2 * code + 1]`` its eta**beta_LS.

    Returns the last row index, or -1 when the ant dead-ends or reaches row ``limit`` first.
    When ``k0 == 0`` and the goal is reached, ``cost`` receives the path's objective,
    accumulated exactly as :func:`evaluate` does; otherwise ``cost[C_FEASIBLE]`` is -1.
    """
    free_edge, clear, log_eta, goal_mask, vessels, zone_p, speeds, power_W, accel_J, obj_w, \
        prior, ip, fp, eta_ls, hdist, px, py, offs, log_move, viable, turn_J, sz_edge, \
        sz_node = P
    substeps = ip[I_SUBSTEPS]
    max_stops = ip[I_MAX_STOPS]
    ls_vessels = ip[I_LS_VESSELS] == 1 and vessels.shape[0] > 0
    alpha_ls = fp[F_ALPHA_LS]
    escape_out = ip[I_ESCAPE_OUT] == 1
    res = fp[F_RES]
    stop_dt = fp[F_STOP_DT]
    beta_ls = fp[F_BETA_LS]
    blue2 = fp[F_BLUE2]
    green2 = fp[F_GREEN2]
    tgt = max(target, 0)
    tx = px[tgt]
    ty = py[tgt]
    progress = ip[I_HEUR] == 1
    spacing = max(ip[I_TURN_SPACING], 3) if rule == RULE_CURVE else ip[I_TURN_SPACING]
    stop_eta = 1.0 / (stop_dt * speeds[2] + 0.5 * res)
    stop_eta_b = stop_eta ** beta
    stop_eta_bls = stop_eta ** beta_ls
    table = progress and eta_stamp[eta_stamp.shape[0] - 1] >= 0
    n_last = px.shape[0] - 1

    # Candidate c of a step, in a fixed layout: for c < 9 the move (c // 3 - 1) directions
    # round from the heading at speed mode c % 3 + 1, c = 9 the stop; w[c] is its weight, 0
    # when it is not allowed (the roulette then draws what it would among the allowed ones);
    # w[10 + c] is the running sum of w[:c + 1], accumulated in the order roulette() adds;
    # w[20 + 3 * lc + mo - 1] the duration of a move of step-length class lc at speed mode mo.
    w = np.empty(29)
    for lc in range(3):
        for mo in range(1, 4):
            w[20 + 3 * lc + mo - 1] = _DIR_LEN[_CLASS_DIR[lc]] * res / speeds[mo]

    for j in range(k0 + 1):
        visited[node[j]] = vstamp
    stops = 0
    j = k0
    while j > 0 and modes[j] == 0:
        stops += 1
        j -= 1
    last_turn = -100
    for j in range(1, k0 + 1):
        if dirs[j] != dirs[j - 1]:
            last_turn = j
    e = 0.0
    pici = 0.0
    dteta = 0.0
    stop = 0.0
    dist = 0.0
    cost[C_FEASIBLE] = -1.0

    k = k0
    while True:
        cur = node[k]
        if target >= 0:
            if cur == target:
                return k
        elif goal_mask[cur]:
            if k0 == 0:
                finish_cost(obj_w, e, times[k], pici, dteta, stop, dist, 0, cost)
            return k
        if k >= limit:
            return -1
        d0 = dirs[k]
        cm = modes[k]
        cx = px[cur]
        cy = py[cur]
        total = 0.0
        for dd in range(-1, 2):
            d = (d0 + dd) & 15
            # without branches (they mispredict): a move not allowed gets weight 0
            if table:  # the move's code: is the edge free, into a viable state?
                code = eta_stamp[cur * 16 + d]
                nxt = min(max(cur + offs[d], 0), n_last)
                ok = (code > 0) & ((dd == 0) | (k + 1 - last_turn >= spacing)) \
                    & (visited[nxt] != vstamp)
            else:
                code = 0
                fe = free_edge[cur, d]
                nxt = cur + offs[d] if fe else cur
                ok = fe & ((dd == 0) | (k + 1 - last_turn >= spacing)) & (visited[nxt] != vstamp) \
                    & viable[nxt * 16 + d]
            if rule == RULE_ACO:
                tn = tau[nxt]
                if table:
                    eb = eta_pow[2 * code]
                elif progress:
                    eb = math.exp(beta * log_move[cur * 16 + d])
                else:
                    eb = eta_pow_at(nxt, eta_pow, eta_stamp, log_eta, beta, it)
                base = tn * eb
            elif rule == RULE_OUT_TETA:
                dn = clear[nxt]
                if ls_vessels:
                    dv = vessel_clearance(vessels, px[nxt], py[nxt],
                                          times[k] + _DIR_LEN[d] * res / speeds[2], math.inf)
                    dv = dv if alpha_ls == 1.0 else dv ** alpha_ls
                    if dv < dn:
                        dn = dv
                if table:
                    eb = eta_pow[2 * code + 1]
                else:
                    eb = math.exp(beta_ls * log_move[cur * 16 + d]) if progress else eta_ls[nxt]
                base = dn * eb
            else:
                base = tau[nxt] * (math.hypot(px[nxt] - tx, py[nxt] - ty) + res) ** -beta
            lc = _DIR_CLASS[d]
            for mo in range(1, 4):
                tv = tau_v[cur, mo]
                wc = base * tv * sp_pow[cm, mo, lc] if ok else 0.0
                w[3 * dd + 2 + mo] = wc
                total += wc
                w[3 * dd + 12 + mo] = total
        if stops < max_stops:
            if rule == RULE_ACO:
                tn = tau[cur]
                if progress:
                    eb = stop_eta_b
                else:
                    eb = eta_pow_at(cur, eta_pow, eta_stamp, log_eta, beta, it)
                base = tn * eb
            elif rule == RULE_OUT_TETA:
                dn = clear[cur]
                if ls_vessels:
                    dv = vessel_clearance(vessels, cx, cy, times[k] + stop_dt, math.inf)
                    dv = dv if alpha_ls == 1.0 else dv ** alpha_ls
                    if dv < dn:
                        dn = dv
                eb = stop_eta_bls if progress else eta_ls[cur]
                base = dn * eb
            else:
                base = tau[cur] * (math.hypot(cx - tx, cy - ty) + res) ** -beta
            tv = tau_v[cur, 0]
            w[9] = base * tv * sp_pow[cm, 0, 0]
        else:
            w[9] = 0.0
        w[19] = total + w[9]
        while True:
            # roulette(w, 10, state), written out here: a call that takes arrays costs atomic
            # reference counts; with the running sums, the draw is counted without branches
            total = w[19]
            if not total > 0.0:
                return -1
            r = rng_uniform(state) * total
            if r < total:
                c = 0
                for i in range(10):
                    c += w[10 + i] <= r
            else:  # rounded up to the total: roulette returns the last positive weight
                c = -1
                for i in range(10):
                    if w[i] > 0.0:
                        c = i
            if c == 9:
                mo = 0
                d = d0
                nn = cur
                dt = stop_dt
            else:
                mo = c % 3 + 1
                d = (d0 + c // 3 - 1) & 15
                nn = cur + offs[d]
                dt = w[20 + 3 * _DIR_CLASS[d] + mo - 1]
            x1 = px[nn]
            y1 = py[nn]
            red, pc = step_zone(cx, cy, x1, y1, times[k], dt, substeps, vessels, zone_p,
                                blue2, green2)
            if red and not (escape_out and step_leaves_red(cx, cy, x1, y1, times[k], dt,
                                                           substeps, vessels)):
                w[c] = 0.0
                total = 0.0
                for i in range(10):
                    total += w[i]
                    w[10 + i] = total
                continue
            break
        e += power_W[mo] * dt + accel_J[cm, mo]
        e += turn_J[mo] * _TURN_DEG[d0, d]
        pici += pc
        pici += (sz_node[cur] if mo == 0 else sz_edge[cur * 16 + d]) * dt
        dteta += _TURN_DEG[d0, d]
        if mo == 0:
            stop += dt
            stops += 1
        else:
            dist += _DIR_LEN[d] * res
            stops = 0
        k += 1
        node[k] = nn
        dirs[k] = d
        modes[k] = mo
        times[k] = times[k - 1] + dt
        visited[node[k]] = vstamp
        if d != d0:
            last_turn = k
    return -1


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
def out_teta_p1(dirs, n, state):
    """p1 of Out Teta (§5.1): start of the random-length window (``width`` steps, 2 to n/2)
    with the largest total heading change along the path; the first such window on ties.

    On a path that obeys the turn limit every turn is 18.4 or 26.6 degrees, so window totals
    are computed exactly from prefix counts of the two kinds of turn.
    """
    if n < 3:
        return 0
    hi = max(1, n // 2 - 1)
    width = 2 + rng_int(state, hi)
    if width > n:
        width = n
    small = np.zeros(n + 1, dtype=np.int64)  # prefix count of 18.4-degree turns
    large = np.zeros(n + 1, dtype=np.int64)  # prefix count of 26.6-degree (and larger) turns
    for i in range(1, n + 1):
        t = _TURN_DEG[dirs[i - 1], dirs[i]]
        small[i] = small[i - 1] + (1 if 0.0 < t < 20.0 else 0)
        large[i] = large[i - 1] + (1 if t >= 20.0 else 0)
    best = -1.0
    p1 = 0
    for st in range(0, n - width + 1):
        tot = ((small[st + width] - small[st]) * _TURN_SMALL
               + (large[st + width] - large[st]) * _TURN_LARGE)
        if tot > best:
            best = tot
            p1 = st
    return p1


@njit_inner
def curve_runs(dirs, n, run_start, run_end):
    """Runs of convex/concave points (eq. 22-23): |mean(theta over the next 3 steps) -
    mean(theta over the previous 3)| >= 22.5 degrees. Returns the number of runs."""
    theta = np.empty(n + 1)
    theta[0] = _DIR_ANGLE[dirs[0]] * _RAD2DEG
    for i in range(1, n + 1):
        d = (_DIR_ANGLE[dirs[i]] - _DIR_ANGLE[dirs[i - 1]]) * _RAD2DEG
        d = (d + 180.0) % 360.0 - 180.0
        theta[i] = theta[i - 1] + d
    nr = 0
    inside = False
    for i in range(3, n - 2):
        after = (theta[i + 1] + theta[i + 2] + theta[i + 3]) / 3.0
        before = (theta[i] + theta[i - 1] + theta[i - 2]) / 3.0
        convex = abs(after - before) >= 22.5 - 1e-9
        if convex and not inside:
            if nr < run_start.shape[0]:
                run_start[nr] = i
                run_end[nr] = i
                nr += 1
            inside = True
        elif convex:
            run_end[nr - 1] = i
        else:
            inside = False
    return nr


@njit
def local_out_teta(P, tau, tau_v, eta_pow, eta_stamp, it, beta, s_node, s_dirs, s_modes,
                   s_times, n, node, dirs, modes, times, visited, vstamp, state, sp_pow,
                   scratch_cost):
    """ACOLS Out Teta neighbour (§5.1): keep start..p1, rebuild p1..goal with eq. 21, within
    the source path's neighbourhood (at most 10 steps more than the source)."""
    p1 = out_teta_p1(s_dirs, n, state)
    copy_rows(s_node, s_dirs, s_modes, s_times, node, dirs, modes, times, p1)
    limit = min(P[A_IP][I_MAX_STEPS], n + 10)
    return construct(P, tau, tau_v, eta_pow, eta_stamp, it, beta, RULE_OUT_TETA, np.int64(-1), p1,
                     limit, node, dirs, modes, times, visited, vstamp, state,
                     sp_pow, scratch_cost)


@njit
def local_curve(P, tau, tau_v, eta_pow, eta_stamp, it, beta, s_node, s_dirs, s_modes, s_times,
                n, node, dirs, modes, times, visited, vstamp, state, run_start, run_end, sp_pow,
                scratch_cost):
    """ACOLS Curve Path neighbour (§5.2): rebuild the stretch p1..p2 around a run of convex or
    concave points (eq. 22-23) with the ACO rule and the curvature limit, keep the rest.

    Returns the last row index, -1 when the rebuild failed, -2 when the path has no curve.
    """
    nr = curve_runs(s_dirs, n, run_start, run_end)
    if nr == 0:
        return -2
    r = rng_int(state, nr)
    p1 = max(0, run_start[r] - 2)
    p2 = min(n, run_end[r] + 3)
    copy_rows(s_node, s_dirs, s_modes, s_times, node, dirs, modes, times, p1)
    max_steps = P[A_IP][I_MAX_STEPS]
    limit = min(max_steps - (n - p2), p1 + 3 * (p2 - p1) + 6)
    k = construct(P, tau, tau_v, eta_pow, eta_stamp, it, beta, RULE_CURVE, s_node[p2], p1, limit,
                  node, dirs, modes, times, visited, vstamp, state, sp_pow, scratch_cost)
    if k < 0:
        return -1
    if p2 < n:
        dp = (s_dirs[p2 + 1] - dirs[k]) % 16
        if dp != 0 and dp != 1 and dp != 15:
            return -1
    for j in range(p2 + 1, n + 1):
        k += 1
        node[k] = s_node[j]
        dirs[k] = s_dirs[j]
        modes[k] = s_modes[j]
    return k


@njit_inner
def start_row(P, node, dirs, modes, times):
    ip = P[A_IP]
    node[0] = ip[I_START]
    dirs[0] = ip[I_START_DIR]
    modes[0] = ip[I_START_MODE]
    times[0] = 0.0


@njit
def rank(pcost, n, order):
    """``order[:n] = np.argsort(pcost[:n, C_OF], kind='mergesort')``: stable, NaN last, by
    insertion (n is a population: tens); compiles in a fraction of numpy's sort."""
    for i in range(n):
        x = pcost[i, C_OF]
        j = i
        while j > 0:
            y = pcost[order[j - 1], C_OF]
            if x < y or (y != y and x == x):
                order[j] = order[j - 1]
                j -= 1
            else:
                break
        order[j] = i


@njit_inner
def evaporate(tau, keep, tau_min):
    """Eq. 1's evaporation tau <- (1 - lambda) tau, floored at tau_min, in one flat loop
    (which LLVM vectorises)."""
    for i in range(tau.shape[0]):
        v = tau[i] * keep
        tau[i] = v if v > tau_min else tau_min


@njit
def deposit(tau, tau_v, node, modes, n, amount, per_row, stamp, count, n_nodes):
    """Eq. 2: ``amount`` on the points of a path (rows 0..n), and on the speed mode taken from
    each point. Once per point (a stop repeats its point: it deposits once), or, with
    ``per_row``, once per row (the first reading: a point held by 16 stop rows got 16
    deposits). ``stamp[:n_nodes]`` marks points, ``stamp[n_nodes:]`` (point, mode) pairs,
    with ``count``, a number new to this deposit."""
    for k in range(n + 1):
        nd = node[k]
        if per_row or stamp[nd] != count:
            stamp[nd] = count
            tau[nd] += amount
    for k in range(1, n + 1):
        pv = node[k - 1] * 4 + modes[k]
        if per_row or stamp[n_nodes + pv] != count:
            stamp[n_nodes + pv] = count
            tau_v[node[k - 1], modes[k]] += amount


@njit
def run_colony(P, variant, iterations, state, tau, tau_v, init_node, init_dirs, init_modes,
               init_n, best_node, best_dirs, best_modes, best_times, best_cost, conv, stats):
    """ACO (§4.1) and ACOLS (§5) over ``iterations``; returns the best path's last row index.

    Each iteration: ``population - n_q * n_best`` ants search globally (eq. 3); for ACOLS, each
    of the ``n_q`` best of them gets ``n_best`` neighbours by local search (Out Teta, Curve
    Path, or Out Teta then Curve Path for O/C); pheromone evaporates everywhere (eq. 1,
    floored at tau_min) and the ``n_deposit`` best ants deposit Q/j on their grid points
    (eq. 2), and on the speed mode chosen at each point. ``tau``/``tau_v`` are updated in place
    (a warm start passes the previous ones back in), ``init_*`` is an optional seed path.
    ``conv[it]`` is the best objective so far; ``stats`` counts ants built, infeasible ants,
    local-search attempts and local-search neighbours that became the iteration's best.
    """
    ip = P[A_IP]
    fp = P[A_FP]
    pop = ip[I_POP]
    S = ip[I_MAX_STEPS]
    n_nodes = ip[I_NX] * ip[I_NY]
    n_dep = ip[I_NDEP]
    n_q = ip[I_NQ]
    n_best = ip[I_NBEST]
    q_dep = fp[F_Q]
    keep = 1.0 - fp[F_EVAP]
    tau_min = fp[F_TAU_MIN]
    beta0 = fp[F_BETA0]
    beta1 = fp[F_BETA1]
    pn = np.zeros((pop, S + 1), dtype=np.int64)
    pd = np.zeros((pop, S + 1), dtype=np.int64)
    pm = np.zeros((pop, S + 1), dtype=np.int64)
    pt = np.zeros((pop, S + 1))
    pcost = np.zeros((pop, N_COST))
    plen = np.zeros(pop, dtype=np.int64)
    eta_pow = np.zeros(n_nodes * 16)
    # narrow integers, for the cache: a table index (< 2**15) or an iteration stamp (from
    # 32,768 iterations on, a stamp never matches: recomputed, same results), and ant stamps
    # (visited is reset before they reach 2**30)
    eta_stamp = np.full(n_nodes * 16, -1, dtype=np.int16)
    visited = np.zeros(n_nodes, dtype=np.int32)
    sn = np.zeros(S + 1, dtype=np.int64)
    sd = np.zeros(S + 1, dtype=np.int64)
    sm = np.zeros(S + 1, dtype=np.int64)
    st = np.zeros(S + 1)
    run_start = np.zeros(S + 1, dtype=np.int64)
    run_end = np.zeros(S + 1, dtype=np.int64)
    cost = np.zeros(N_COST)
    sp_pow = np.zeros((4, 4, 3))
    dep_rows = ip[I_DEP_ROWS] == 1
    dstamp = np.zeros(n_nodes * 5, dtype=np.int64)  # node, then node * 4 + mode, per deposit
    dcount = 0
    order = np.zeros(pop, dtype=np.int64)
    vstamp = 0
    best_n = -1
    best_cost[C_OF] = np.inf
    if init_n > 0:
        evaluate(P, init_node, init_dirs, init_modes, init_n, st, cost)
        if cost[C_FEASIBLE] > 0.0:
            copy_rows(init_node, init_dirs, init_modes, st, best_node, best_dirs, best_modes,
                      best_times, init_n)
            copy_vec(cost, best_cost)
            best_n = init_n
    nls = n_q * n_best if variant != ACO else 0
    ng = pop - nls
    tau_v_flat = tau_v.reshape(tau_v.size)  # a view: one flat loop evaporates it
    alpha = fp[F_ALPHA]
    if alpha == 1.0:
        tau_a = tau
        tau_va = tau_v
    else:
        tau_a = tau ** alpha
        tau_va = tau_v ** alpha
    # progress heuristic: the moves coded (construct's eta_stamp, see move_codes) and eta**beta
    # of their distinct log eta values tabulated in eta_pow, refreshed every iteration (the same
    # exp() of the same product, so the same results), unless the run is too short to pay for
    # making it (~3 ns a move)
    n_val = 0
    values = np.empty(0)
    if ip[I_HEUR] == 1 and iterations * pop * 256 >= n_nodes * 16:
        values = np.empty(n_nodes * 16)
        n_val = move_codes(P[A_FREE_EDGE], P[A_OFFSETS], P[A_VIABLE], P[A_LOG_MOVE], eta_stamp,
                           values, 8192)
        eta_pow[0] = 0.0  # code 0, not a move
        eta_pow[1] = 0.0
        for j in range(n_val):
            eta_pow[2 * j + 3] = math.exp(fp[F_BETA_LS] * values[j])
    for it in range(iterations):
        if vstamp >= 1 << 30:
            visited[:] = 0
            vstamp = 0
        beta = beta0 + (beta1 - beta0) * it / max(1, iterations - 1)
        speed_eta_pow(P, beta, sp_pow)
        for j in range(n_val):
            eta_pow[2 * j + 2] = math.exp(beta * values[j])
        for a in range(pop):
            start_row(P, pn[a], pd[a], pm[a], pt[a])
        for a in range(pop):
            if a >= ng:
                break
            vstamp += 1
            n = construct(P, tau_a, tau_va, eta_pow, eta_stamp, it, beta, RULE_ACO, -1, 0, S,
                          pn[a], pd[a], pm[a], pt[a], visited, vstamp, state, sp_pow, pcost[a])
            plen[a] = n
            stats[0] += 1
            if n < 0 or pcost[a, C_FEASIBLE] == 0.0:
                pcost[a, C_OF] = np.inf
                pcost[a, C_FEASIBLE] = 0.0
                stats[1] += 1
        if nls > 0:
            rank(pcost, ng, order)
            for qi in range(n_q):
                src = -1
                if qi < ng and pcost[order[qi], C_FEASIBLE] > 0.0:
                    src = order[qi]
                for b in range(n_best):
                    a = ng + qi * n_best + b
                    vstamp += 1
                    stats[0] += 1
                    n = -1
                    if src >= 0 or best_n >= 0:
                        if src >= 0:
                            s_node, s_dirs, s_modes, s_times, s_n = (pn[src], pd[src], pm[src],
                                                                     pt[src], plen[src])
                        else:
                            s_node, s_dirs, s_modes, s_times, s_n = (best_node, best_dirs,
                                                                     best_modes, best_times,
                                                                     best_n)
                        stats[2] += 1
                        if variant == OUT_TETA or variant == OC:
                            n = local_out_teta(P, tau_a, tau_va, eta_pow, eta_stamp, it, beta,
                                               s_node, s_dirs, s_modes, s_times, s_n, pn[a],
                                               pd[a], pm[a], pt[a], visited, vstamp, state,
                                               sp_pow, cost)
                            if variant == OC and n >= 0:
                                # (construct has set the times evaluate() would: the same sums)
                                copy_rows(pn[a], pd[a], pm[a], pt[a], sn, sd, sm, st, n)
                                vstamp += 1
                                n2 = local_curve(P, tau_a, tau_va, eta_pow, eta_stamp, it, beta,
                                                 sn, sd, sm, st, n, pn[a], pd[a], pm[a], pt[a],
                                                 visited, vstamp, state, run_start, run_end,
                                                 sp_pow, cost)
                                if n2 >= 0:
                                    n = n2
                                else:
                                    copy_rows(sn, sd, sm, st, pn[a], pd[a], pm[a], pt[a], n)
                        else:
                            n = local_curve(P, tau_a, tau_va, eta_pow, eta_stamp, it, beta, s_node,
                                            s_dirs, s_modes, s_times, s_n, pn[a], pd[a], pm[a],
                                            pt[a], visited, vstamp, state, run_start, run_end,
                                            sp_pow, cost)
                    if n == -2 or (src < 0 and best_n < 0):
                        start_row(P, pn[a], pd[a], pm[a], pt[a])
                        n = construct(P, tau_a, tau_va, eta_pow, eta_stamp, it, beta, RULE_ACO, -1,
                                      0, S, pn[a], pd[a], pm[a], pt[a], visited, vstamp, state,
                                      sp_pow, cost)
                    plen[a] = n
                    if n >= 0:
                        evaluate(P, pn[a], pd[a], pm[a], n, pt[a], pcost[a])
                    if n < 0 or pcost[a, C_FEASIBLE] == 0.0:
                        pcost[a, C_OF] = np.inf
                        pcost[a, C_FEASIBLE] = 0.0
                        stats[1] += 1
        rank(pcost, pop, order)
        if nls > 0 and order[0] >= ng and pcost[order[0], C_FEASIBLE] > 0.0:
            stats[3] += 1
        evaporate(tau, keep, tau_min)
        evaporate(tau_v_flat, keep, tau_min)
        for j in range(min(n_dep, pop)):
            a = order[j]
            if pcost[a, C_FEASIBLE] == 0.0:
                break
            dcount += 1
            deposit(tau, tau_v, pn[a], pm[a], plen[a], q_dep / (j + 1), dep_rows, dstamp,
                    dcount, n_nodes)
        if ip[I_ELITIST] > 0 and best_n >= 0:
            dcount += 1
            deposit(tau, tau_v, best_node, best_modes, best_n, q_dep, dep_rows, dstamp, dcount,
                    n_nodes)
        if alpha != 1.0:
            for i in range(n_nodes):
                tau_a[i] = tau[i] ** alpha
                for mo in range(4):
                    tau_va[i, mo] = tau_v[i, mo] ** alpha
        a = order[0]
        if pcost[a, C_FEASIBLE] > 0.0 and pcost[a, C_OF] < best_cost[C_OF]:
            best_n = plen[a]
            copy_rows(pn[a], pd[a], pm[a], pt[a], best_node, best_dirs, best_modes, best_times,
                      best_n)
            copy_vec(pcost[a], best_cost)
        conv[it] = best_cost[C_OF]
    return best_n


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
    for p in range(npart):
        for i in range(K):
            f = (i + 1.0) / (K + 1.0)
            u1 = max(rng_uniform(state), 1e-300)
            u2 = rng_uniform(state)
            rad = math.sqrt(-2.0 * math.log(u1))
            pos[p, 2 * i] = sx + f * (gx - sx) + spread * rad * math.cos(2.0 * math.pi * u2)
            pos[p, 2 * i + 1] = sy + f * (gy - sy) + spread * rad * math.sin(2.0 * math.pi * u2)
        for i in range(K + 1):
            pos[p, 2 * K + i] = lo[2 * K + i] + rng_uniform(state) * (hi[2 * K + i] - lo[2 * K + i])
        for j in range(dim):
            pos[p, j] = min(max(pos[p, j], lo[j]), hi[j])
            vel[p, j] = (rng_uniform(state) - 0.5) * vmax[j]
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
                for j in range(dim):
                    r1 = rng_uniform(state)
                    r2 = rng_uniform(state)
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
