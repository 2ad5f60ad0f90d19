"""The colony: ant construction (eq. 3, 21-23), the ACOLS local searches (§5.1, §5.2), ranking,
evaporation and deposit (eq. 1-2), and :func:`run_colony`, ACO and ACOLS over iterations.
"""

from __future__ import annotations

import math

import numpy as np

from numba import prange

from usv_interfaces_py._jit import njit, njit_inner, njit_parallel
from ..cost import C_FEASIBLE, C_OF, N_COST, step_zone
from .layout import (A_FP, A_FREE_EDGE, A_IP, A_LOG_ETA, A_LOG_MOVE, A_OFFSETS, A_VIABLE, ACO,
                     F_ALPHA, F_ALPHA_LS, F_BETA0, F_BETA1, F_BETA_LS, F_BLUE2, F_EVAP, F_GREEN2,
                     F_Q, F_RES, F_STOP_DT, F_TAU_MIN, I_DEP_ROWS, I_ELITIST, I_ESCAPE_OUT, I_HEUR,
                     I_LS_VESSELS, I_MAX_STEPS, I_MAX_STOPS, I_NBEST, I_NDEP, I_NQ, I_NX, I_NY,
                     I_POP, I_SUBSTEPS, I_TURN_SPACING, OC, OUT_TETA, RULE_ACO, RULE_CURVE,
                     RULE_OUT_TETA)
from .path import (copy_rows, copy_vec, evaluate, finish_cost, start_row, step_leaves_red,
                   vessel_clearance)
from .streams import rng_int, rng_uniform, stream_start
from .tables import (_CLASS_DIR, _DIR_ANGLE, _DIR_CLASS, _DIR_LEN, _RAD2DEG, _TURN_DEG, _TURN_LARGE,
                     _TURN_SMALL, move_codes, speed_eta_pow)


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
    With the other heuristics, ``eta_pow[node]`` holds eta(node)**beta for this iteration
    (:func:`run_colony` tabulates it before the ants start). Construct writes only the ant's
    own arrays (``node`` ... ``times``, ``visited``, ``state``, ``cost``), so that ants can
    be built in parallel.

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
                    eb = eta_pow[nxt]  # tabulated by run_colony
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
                    eb = eta_pow[cur]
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


@njit_parallel
def build_ants(P, tau, tau_v, eta_pow, eta_stamp, it, beta, key, ng, pn, pd, pm, pt, plen, pcost,
               visited, vst, astate, sp_pow):
    """The iteration's global ants 0..ng-1, each from the start (eq. 3), in parallel.

    Ant ``a`` draws from its own stream (:func:`stream_start` of ``key``, ``it``, ``a``) and
    writes only its own rows (``pn[a]`` ... ``pcost[a]``, ``visited[a]``, ``vst[a]``,
    ``astate[a]``); everything else is read-only here, so the ants come out the same in any
    order and on any number of threads. An ant with no feasible path gets OF = inf.
    """
    S = P[A_IP][I_MAX_STEPS]
    for a in prange(ng):
        stream_start(key, it, a, astate[a])
        vs = next_stamp(visited[a], vst[a])
        vst[a] = vs
        start_row(P, pn[a], pd[a], pm[a], pt[a])
        n = construct(P, tau, tau_v, eta_pow, eta_stamp, it, beta, RULE_ACO, -1, 0, S, pn[a],
                      pd[a], pm[a], pt[a], visited[a], vs, astate[a], sp_pow, pcost[a])
        plen[a] = n
        if n < 0 or pcost[a, C_FEASIBLE] == 0.0:
            pcost[a, C_OF] = np.inf
            pcost[a, C_FEASIBLE] = 0.0


@njit_parallel
def local_ants(P, variant, tau, tau_v, eta_pow, eta_stamp, it, beta, key, ng, order, pn, pd, pm,
               pt, plen, pcost, best_node, best_dirs, best_modes, best_times, best_n, visited,
               vst, astate, sp_pow, sn, sd, sm, st, run_start, run_end, lcost, tried):
    """ACOLS: the ``n_q * n_best`` local-search ants ``ng..pop-1``, in parallel (§5).

    Slot ``ng + qi * n_best + b`` searches around the ``qi``-th best global ant (``order``),
    or around the best path so far when that ant is infeasible; with neither, or when Curve
    Path finds no curve, it is a fresh ant. Each slot draws from its own stream and writes
    only its own rows (``sn[li]`` ... ``lcost[li]``, ``tried[li]``: 1 when it searched);
    the global ants' rows and the best path are read-only here.
    """
    n_best = P[A_IP][I_NBEST]
    nls = P[A_IP][I_NQ] * n_best
    S = P[A_IP][I_MAX_STEPS]
    for li in prange(nls):
        qi = li // n_best
        a = ng + li
        stream_start(key, it, a, astate[a])
        vs = next_stamp(visited[a], vst[a])
        src = -1
        if qi < ng and pcost[order[qi], C_FEASIBLE] > 0.0:
            src = order[qi]
        n = -1
        tried[li] = 0
        if src >= 0 or best_n >= 0:
            if src >= 0:
                s_node, s_dirs, s_modes, s_times, s_n = pn[src], pd[src], pm[src], pt[src], \
                    plen[src]
            else:
                s_node, s_dirs, s_modes, s_times, s_n = best_node, best_dirs, best_modes, \
                    best_times, best_n
            tried[li] = 1
            if variant == OUT_TETA or variant == OC:
                n = local_out_teta(P, tau, tau_v, eta_pow, eta_stamp, it, beta, s_node, s_dirs,
                                   s_modes, s_times, s_n, pn[a], pd[a], pm[a], pt[a],
                                   visited[a], vs, astate[a], sp_pow, lcost[li])
                if variant == OC and n >= 0:
                    # (construct has set the times evaluate() would: the same sums)
                    copy_rows(pn[a], pd[a], pm[a], pt[a], sn[li], sd[li], sm[li], st[li], n)
                    vs = next_stamp(visited[a], vs)
                    n2 = local_curve(P, tau, tau_v, eta_pow, eta_stamp, it, beta, sn[li],
                                     sd[li], sm[li], st[li], n, pn[a], pd[a], pm[a], pt[a],
                                     visited[a], vs, astate[a], run_start[li], run_end[li],
                                     sp_pow, lcost[li])
                    if n2 >= 0:
                        n = n2
                    else:
                        copy_rows(sn[li], sd[li], sm[li], st[li], pn[a], pd[a], pm[a], pt[a], n)
            else:
                n = local_curve(P, tau, tau_v, eta_pow, eta_stamp, it, beta, s_node, s_dirs,
                                s_modes, s_times, s_n, pn[a], pd[a], pm[a], pt[a], visited[a],
                                vs, astate[a], run_start[li], run_end[li], sp_pow, lcost[li])
        if n == -2 or (src < 0 and best_n < 0):
            start_row(P, pn[a], pd[a], pm[a], pt[a])
            n = construct(P, tau, tau_v, eta_pow, eta_stamp, it, beta, RULE_ACO, -1, 0, S,
                          pn[a], pd[a], pm[a], pt[a], visited[a], vs, astate[a], sp_pow,
                          lcost[li])
        vst[a] = vs
        plen[a] = n
        if n >= 0:
            evaluate(P, pn[a], pd[a], pm[a], n, pt[a], pcost[a])
        if n < 0 or pcost[a, C_FEASIBLE] == 0.0:
            pcost[a, C_OF] = np.inf
            pcost[a, C_FEASIBLE] = 0.0


@njit_inner
def next_stamp(visited, vs):
    """The next ant stamp of a ``visited`` row after ``vs`` (the row is cleared before the
    stamps reach 2**30)."""
    vs += 1
    if vs >= 1 << 30:
        for i in range(visited.shape[0]):
            visited[i] = 0
        vs = 1
    return vs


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

    ``state[0]`` is the run's key (``seed_state(seed)``, left as it is): ant ``a`` of
    iteration ``it`` draws from stream (``it``, ``a``) (:func:`stream_start`). The ants of an
    iteration are built in parallel (:func:`build_ants`, :func:`local_ants`: numba threads,
    ``numba.set_num_threads`` or ``NUMBA_NUM_THREADS``); ranking, evaporation and deposits
    follow in ant order, so the result does not depend on the number of threads.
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
    key = state[0]
    pn = np.zeros((pop, S + 1), dtype=np.int64)
    pd = np.zeros((pop, S + 1), dtype=np.int64)
    pm = np.zeros((pop, S + 1), dtype=np.int64)
    pt = np.zeros((pop, S + 1))
    pcost = np.zeros((pop, N_COST))
    plen = np.zeros(pop, dtype=np.int64)
    eta_pow = np.zeros(n_nodes * 16)
    # the moves' codes (a table index < 2**15, see move_codes), all -1 without the table
    eta_stamp = np.full(n_nodes * 16, -1, dtype=np.int16)
    # per ant: visited stamps (narrow: each row is cleared before its stamps reach 2**30),
    # the stream, and, for the local searches, scratch rows
    visited = np.zeros((pop, n_nodes), dtype=np.int32)
    vst = np.zeros(pop, dtype=np.int64)
    astate = np.zeros((pop, 1), dtype=np.uint64)
    nls = n_q * n_best if variant != ACO else 0
    ng = pop - nls
    nl1 = max(nls, 1)
    sn = np.zeros((nl1, S + 1), dtype=np.int64)
    sd = np.zeros((nl1, S + 1), dtype=np.int64)
    sm = np.zeros((nl1, S + 1), dtype=np.int64)
    st = np.zeros((nl1, S + 1))
    run_start = np.zeros((nl1, S + 1), dtype=np.int64)
    run_end = np.zeros((nl1, S + 1), dtype=np.int64)
    lcost = np.zeros((nl1, N_COST))
    tried = np.zeros(nl1, dtype=np.int64)
    cost = np.zeros(N_COST)
    sp_pow = np.zeros((4, 4, 3))
    dep_rows = ip[I_DEP_ROWS] == 1
    dstamp = np.zeros(n_nodes * 5, dtype=np.int64)  # node, then node * 4 + mode, per deposit
    dcount = 0
    order = np.zeros(pop, dtype=np.int64)
    best_n = -1
    best_cost[C_OF] = np.inf
    if init_n > 0:
        evaluate(P, init_node, init_dirs, init_modes, init_n, st[0], cost)
        if cost[C_FEASIBLE] > 0.0:
            copy_rows(init_node, init_dirs, init_modes, st[0], best_node, best_dirs, best_modes,
                      best_times, init_n)
            copy_vec(cost, best_cost)
            best_n = init_n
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
    # making it (~3 ns a move); the other heuristics: eta**beta of every node tabulated in
    # eta_pow every iteration (the ants only read it)
    progress = ip[I_HEUR] == 1
    log_eta = P[A_LOG_ETA]
    n_val = 0
    values = np.empty(0)
    if progress and iterations * pop * 256 >= n_nodes * 16:
        values = np.empty(n_nodes * 16)
        n_val = move_codes(P[A_FREE_EDGE], P[A_OFFSETS], P[A_VIABLE], P[A_LOG_MOVE], eta_stamp,
                           values, 8192)
        eta_pow[0] = 0.0  # code 0, not a move
        eta_pow[1] = 0.0
        for j in range(n_val):
            eta_pow[2 * j + 3] = math.exp(fp[F_BETA_LS] * values[j])
    for it in range(iterations):
        beta = beta0 + (beta1 - beta0) * it / max(1, iterations - 1)
        speed_eta_pow(P, beta, sp_pow)
        for j in range(n_val):
            eta_pow[2 * j + 2] = math.exp(beta * values[j])
        if not progress:
            for i in range(n_nodes):
                eta_pow[i] = math.exp(beta * log_eta[i])
        build_ants(P, tau_a, tau_va, eta_pow, eta_stamp, it, beta, key, ng, pn, pd, pm, pt, plen,
                   pcost, visited, vst, astate, sp_pow)
        stats[0] += ng
        for a in range(ng):
            if pcost[a, C_FEASIBLE] == 0.0:
                stats[1] += 1
        if nls > 0:
            rank(pcost, ng, order)
            local_ants(P, variant, tau_a, tau_va, eta_pow, eta_stamp, it, beta, key, ng, order,
                       pn, pd, pm, pt, plen, pcost, best_node, best_dirs, best_modes, best_times,
                       best_n, visited, vst, astate, sp_pow, sn, sd, sm, st, run_start, run_end,
                       lcost, tried)
            stats[0] += nls
            for li in range(nls):
                stats[2] += tried[li]
                if pcost[ng + li, C_FEASIBLE] == 0.0:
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
