"""Compiled block stepping of :meth:`usv_sim.simulation.Simulation.advance` (numba).

One call of :func:`advance_block` runs up to ``n`` steps of :meth:`Simulation.step` (or
:meth:`Simulation.hold`) in one compiled loop: the LOS guidance and autopilot of
:class:`usv_sim.guidance.LOSGuidance`, the CyberShip II step (:func:`usv_sim.cybership2._step`),
the positions of the passive (``straight``, ``route``, ``''``) vessels
(:meth:`usv_sim.traffic._Route.at`), the hull judging (:func:`usv_sim._judge.judge_step`) and
the 1 Hz sampling of :class:`usv_sim.colregs_judge.ColregJudge` (into a buffer the caller
hands to ``ColregJudge.update``). The arithmetic is the Python code's, operation for
operation (``math.hypot`` is CPython's, :func:`usv_sim._judge.py_hypot`), so the states, the
figures and the events are bit-identical to stepping one :meth:`Simulation.step` at a time
(``test/test_sim_advance.py`` checks it). One thing differs, not in value: the guidance's
attributes and the last :class:`ActuatorCommand` the caller builds from the kernel's numbers
are Python floats, where the per-step path leaves numpy scalars of the same values (its
arithmetic mixes in the plan's ``np.float64`` elements).

It returns to Python (status ``ST_*``) where Python has work the kernel does not do: after a
step that flagged events (the caller records them), before a step whose plan segment's
propeller feedforward is not yet known (the caller asks ``LOSGuidance._feedforward``, whose
caches then fill in the order of the per-step path), before a step whose command is not
finite (the caller raises as :meth:`Simulation.step` does), and when the sample buffer is full.

Array layouts are the ``G_*`` (guidance constants), ``GS_*`` (guidance state), ``R_*``
(vessels) and ``O_*`` (outputs) constants.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py._jit import njit

from ._judge import S_REACHED, judge_step, py_hypot
from .cybership2 import _T, STATE_SIZE, _step

# guidance constants G
(G_ACCEPT, G_LOOKAHEAD, G_CAP, G_RATE_FF, G_KP, G_TI, G_TD, G_TU, G_KU, G_RUDDER_SPEED,
 G_DELTA_MAX, G_N_MAX, G_N_MIN, G_BRAKE) = range(14)
N_G = 14
# guidance state GS (LOSGuidance's attributes)
(GS_SEGMENT, GS_XTE, GS_U_REF, GS_R_REF, GS_PSI_REF, GS_HAS_PSI_REF, GS_I_PSI,
 GS_I_U) = range(8)
N_GS = 8
# vessels R (one row per vessel: the route of usv_sim.traffic._Route)
R_ID, R_SPEED, R_LENGTH, R_BEAM, R_HEADING0, R_LAST_DX, R_LAST_DY = range(7)
N_R = 7
# outputs O: the last step's time and pose (for event records), its command, the u_ref
# whose feedforward is asked for (ST_NEED_FF)
O_T, O_X, O_Y, O_CMD, O_U_REF = 0, 1, 2, 3, 8
N_O = 9

ST_DONE, ST_EVENTS, ST_NEED_FF, ST_BAD_COMMAND, ST_BAD_ID, ST_SAMPLES_FULL = range(6)

_HALF_PI = 0.5 * math.pi


@njit
def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


@njit
def _reference(t, x, y, yaw, plan, G, GS):
    """``LOSGuidance._reference``: (psi_d, u_ref); moves ``GS`` on as it moves its
    attributes (segment, cross-track error, r_ref)."""
    k = plan.shape[0]
    accept = G[G_ACCEPT]
    while GS[GS_SEGMENT] < k - 1:
        i = int(GS[GS_SEGMENT])
        p0x, p0y, p1x, p1y = plan[i, 1], plan[i, 2], plan[i + 1, 1], plan[i + 1, 2]
        sx, sy = p1x - p0x, p1y - p0y
        length = py_hypot(sx, sy)
        if length < 1e-6:  # a stop: wait here until the next stamp
            if t >= plan[i + 1, 0]:
                GS[GS_SEGMENT] += 1.0
                continue
            GS[GS_XTE] = 0.0
            psi = plan[i, 3] if GS[GS_HAS_PSI_REF] == 0.0 else GS[GS_PSI_REF]
            return psi, 0.0
        along = ((x - p0x) * sx + (y - p0y) * sy) / length
        last = i + 2 == k
        if along >= length or (not last and py_hypot(p1x - x, p1y - y) < accept):
            GS[GS_SEGMENT] += 1.0
            continue
        alpha = math.atan2(sy, sx)
        e = (-(x - p0x) * sy + (y - p0y) * sx) / length
        GS[GS_XTE] = e
        dt_plan = plan[i + 1, 0] - plan[i, 0]
        u_ref = length / dt_plan if dt_plan > 0 else plan[i + 1, 4]
        if G[G_RATE_FF] != 0.0 and i + 2 < k:
            GS[GS_R_REF] = G[G_RATE_FF] * u_ref * _curvature(plan, i, alpha, length, accept)
        cut = math.atan(e / G[G_LOOKAHEAD])
        cap = G[G_CAP]
        return _wrap(alpha - min(max(cut, -cap), cap)), u_ref
    GS[GS_XTE] = 0.0
    psi = GS[GS_PSI_REF] if GS[GS_HAS_PSI_REF] != 0.0 else yaw
    return psi, 0.0


@njit
def _curvature(plan, i, alpha, length, arc_m):
    """``guidance._curvature``."""
    q0x, q0y, q1x, q1y = plan[i + 1, 1], plan[i + 1, 2], plan[i + 2, 1], plan[i + 2, 2]
    nxt = py_hypot(q1x - q0x, q1y - q0y)
    if nxt < 1e-6 or length > arc_m or nxt > arc_m:
        return 0.0
    turn = _wrap(math.atan2(q1y - q0y, q1x - q0x) - alpha)
    return turn / (0.5 * (length + nxt))


@njit
def _autopilot(psi_d, u_ref, yaw, u, r, dt, ff, G, GS, cmd):
    """``LOSGuidance._autopilot`` into ``cmd`` (n_port, n_stbd, delta_port, delta_stbd,
    n_bow); ``ff`` the feedforward of ``u_ref`` (unused when u_ref <= 0)."""
    err = _wrap(psi_d - yaw)
    ti, td, tu = G[G_TI], G[G_TD], G[G_TU]
    delta_unsat = G[G_KP] * (err + GS[GS_I_PSI] / ti - td * r)
    au = abs(u)
    limit = G[G_DELTA_MAX] if au <= G[G_RUDDER_SPEED] else \
        G[G_DELTA_MAX] * G[G_RUDDER_SPEED] / au
    if abs(delta_unsat) < limit or err * delta_unsat < 0:  # anti-windup
        GS[GS_I_PSI] += err * dt
    delta = min(max(delta_unsat, -limit), limit)
    ku = G[G_KU]
    eu = u_ref - u
    n_min, n_max = G[G_N_MIN], G[G_N_MAX]
    if u_ref <= 0.0:
        GS[GS_I_U] = 0.0
        f = math.sqrt(min(1.0, abs(u) / G[G_BRAKE]))
        n = n_min * f if u > 0 else n_max * f
    else:
        n_unsat = ff + ku * (eu + GS[GS_I_U] / tu)
        if n_min < n_unsat < n_max or eu * n_unsat < 0:
            GS[GS_I_U] += eu * dt
        n = min(max(n_unsat, n_min), n_max)
    cmd[0] = n
    cmd[1] = n
    cmd[2] = delta
    cmd[3] = delta
    cmd[4] = 0.0


@njit
def _vessel_rows(t, R, pts, cum, seg_len, headings, n_pts, rows):
    """``Traffic.states(t)`` of passive vessels into ``rows`` (``_Route.at`` per vessel)."""
    for i in range(R.shape[0]):
        speed = R[i, R_SPEED]
        s = speed * (0.0 if 0.0 > t else t)
        m = n_pts[i]
        if m == 1:
            vx = pts[i, 0, 0] + R[i, R_LAST_DX] * s
            vy = pts[i, 0, 1] + R[i, R_LAST_DY] * s
            hdg = R[i, R_HEADING0]
        elif s >= cum[i, m - 1]:
            extra = s - cum[i, m - 1]
            vx = pts[i, m - 1, 0] + R[i, R_LAST_DX] * extra
            vy = pts[i, m - 1, 1] + R[i, R_LAST_DY] * extra
            hdg = headings[i, m - 2]
        else:
            lo, hi = 0, m  # bisect.bisect_right(cum, s) - 1
            while lo < hi:
                mid = (lo + hi) // 2
                if s < cum[i, mid]:
                    hi = mid
                else:
                    lo = mid + 1
            k = lo - 1
            f = (s - cum[i, k]) / seg_len[i, k]
            x0, y0, x1, y1 = pts[i, k, 0], pts[i, k, 1], pts[i, k + 1, 0], pts[i, k + 1, 1]
            vx = x0 + f * (x1 - x0)
            vy = y0 + f * (y1 - y0)
            hdg = headings[i, k]
        rows[i, 0] = R[i, R_ID]
        rows[i, 1] = vx
        rows[i, 2] = vy
        rows[i, 3] = speed * math.cos(hdg)
        rows[i, 4] = speed * math.sin(hdg)
        rows[i, 5] = hdg
        rows[i, 6] = speed
        rows[i, 7] = R[i, R_LENGTH]
        rows[i, 8] = R[i, R_BEAM]


@njit
def advance_block(n, hold, stop_at_goal, dt, coeffs, state, plan, G, GS, ff, R, pts, cum,
                  seg_len, headings, n_pts, rows, ids, S, V, static, I, P, vflags, iflags,
                  colreg, samples, sample_rows, out):
    """Up to ``n`` steps (holds with ``hold``) of :meth:`Simulation.step`; returns (steps
    done, status ``ST_*``, samples written). ``colreg`` = (next sample time, sample period)
    of the ColregJudge, moved on here; each sample is a row t, x, y, yaw, vx, vy of
    ``samples`` with the vessels' rows in ``sample_rows``."""
    k1 = np.empty(STATE_SIZE)
    k2 = np.empty(STATE_SIZE)
    k3 = np.empty(STATE_SIZE)
    k4 = np.empty(STATE_SIZE)
    tmp = np.empty(STATE_SIZE)
    cmd = out[O_CMD:O_CMD + 5]
    n_samples = 0
    cap = samples.shape[0]
    for done in range(n):
        if n_samples == cap:
            return done, ST_SAMPLES_FULL, n_samples
        if hold:
            state[_T] += dt
        else:
            # Simulation.step: the pose and velocity before it, guidance, dynamics
            a = _HALF_PI - state[2]
            x, y, yaw = state[1], state[0], math.atan2(math.sin(a), math.cos(a))
            u, r = state[3], -state[5]
            t = state[_T]
            GS[GS_R_REF] = 0.0
            psi_d, u_ref = _reference(t, x, y, yaw, plan, G, GS)
            f = 0.0
            if u_ref > 0.0:
                f = ff[int(GS[GS_SEGMENT])]
                if math.isnan(f):  # the caller fills it in (LOSGuidance._feedforward)
                    out[O_U_REF] = u_ref
                    return done, ST_NEED_FF, n_samples
            GS[GS_PSI_REF] = psi_d
            GS[GS_HAS_PSI_REF] = 1.0
            GS[GS_U_REF] = u_ref
            _autopilot(psi_d, u_ref, yaw, u, r - GS[GS_R_REF], dt, f, G, GS, cmd)
            for j in range(5):
                if not math.isfinite(cmd[j]):
                    return done, ST_BAD_COMMAND, n_samples
            _step(coeffs, state, cmd, dt, k1, k2, k3, k4, tmp)
        # Simulation._account: the traffic at the new time, then the judging
        t = state[_T]
        a = _HALF_PI - state[2]
        x, y, yaw = state[1], state[0], math.atan2(math.sin(a), math.cos(a))
        u, v = state[3], -state[4]
        _vessel_rows(t, R, pts, cum, seg_len, headings, n_pts, rows)
        n_events = judge_step(dt, t, x, y, yaw, py_hypot(u, v), state[11], rows, ids, S, V,
                              static, I, P, vflags, iflags)
        if n_events < 0:
            return done, ST_BAD_ID, n_samples
        if t >= colreg[0]:  # COLREG judging samples at 1 Hz
            c, s = math.cos(yaw), math.sin(yaw)
            colreg[0] = t + colreg[1] - 1e-9
            samples[n_samples, 0] = t
            samples[n_samples, 1] = x
            samples[n_samples, 2] = y
            samples[n_samples, 3] = yaw
            samples[n_samples, 4] = u * c - v * s
            samples[n_samples, 5] = u * s + v * c
            sample_rows[n_samples, :, :] = rows
            n_samples += 1
        if n_events > 0:
            out[O_T], out[O_X], out[O_Y] = t, x, y
            return done + 1, ST_EVENTS, n_samples
        if stop_at_goal and S[S_REACHED] != 0.0:
            return done + 1, ST_DONE, n_samples
    return n, ST_DONE, n_samples
