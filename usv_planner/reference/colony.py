"""The colony in pure Python (:mod:`usv_planner._kernels.colony`): ant construction (eq. 3,
21-23), the ACOLS local searches (§5.1, §5.2), evaporation and deposit (eq. 1-2), run_colony.
"""

from __future__ import annotations

import math

from .._kernels.layout import (ACO, F_ALPHA, F_ALPHA_LS, F_BETA0, F_BETA1, F_BETA_LS, F_EVAP, F_Q,
                               F_RES, F_STOP_DT, F_TAU_MIN, I_DEP_ROWS, I_ELITIST, I_ESCAPE_OUT,
                               I_HEUR, I_LS_VESSELS, I_MAX_STEPS, I_MAX_STOPS, I_NBEST, I_NDEP,
                               I_NQ, I_NX, I_NY, I_POP, I_TURN_SPACING, OC, OUT_TETA, RULE_ACO,
                               RULE_CURVE, RULE_OUT_TETA)
from ..cost import C_FEASIBLE, C_OF
from .path import (Arrays, Path, _pow, _write_result, cost_vector, evaluate, hypot, step_dt,
                   step_leaves_red, step_zone, vessel_clearance)
from .streams import Rng, roulette, stream
from .tables import _ANGLE, _LEN, _LEN_CLASS, _RAD2DEG, _TURN, speed_eta_pow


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


def _of(cost) -> float:
    """Objective of an ant; an ant without a feasible path (None) ranks after every other."""
    return math.inf if cost is None else cost[C_OF]


def run_colony(P, variant, iterations, state, tau, tau_v, init_node, init_dirs, init_modes,
               init_n, best_node, best_dirs, best_modes, best_times, best_cost, conv, stats):
    """ACO (§4.1) and ACOLS (§5), variants ACO / OUT_TETA / CURVE_PATH / OC; the kernel's
    signature and outputs (``tau``, ``tau_v``, ``best_*``, ``conv``, ``stats``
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
    key = int(state[0])  # the run's key: ant a of iteration it draws from stream(key, it, a)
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

        def fresh_ant(rng: Rng) -> tuple[Path | None, list[float] | None]:
            path = Path.start(pb)
            k, cost = construct(pb, T, Tv, beta, RULE_ACO, -1, path, S, rng, sp_pow)
            return (path, cost) if k >= 0 else (None, None)

        for a in range(n_global):
            paths[a], costs[a] = fresh_ant(stream(key, it, a))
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
                    rng = stream(key, it, a)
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
    return _write_result(best, best_vec, st, stats, best_node, best_dirs, best_modes,
                         best_times, best_cost)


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
