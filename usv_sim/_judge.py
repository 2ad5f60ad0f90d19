"""Compiled per-step judging of :class:`usv_sim.encounter.EncounterLog` (numba).

One call of :func:`judge_step` does what ``EncounterLog.update`` did in Python for one step:
distance, heading change, stop time, zones and Sum P_i C_i, centre and hull CPA, collisions,
island contacts, groundings and margin intrusions, the goal. The arithmetic is the Python
code's, operation for operation, so the figures are bit-identical to it: ``math.hypot`` is
CPython's (:func:`py_hypot`, a port of ``vector_norm`` of ``Modules/mathmodule.c``; the C
library's ``hypot``, which numba calls, differs from it in the last bit for ~0.5 % of
arguments), ``math.remainder`` is IEEE's (exact, so any correct implementation agrees), and
the domain packing is :func:`usv_interfaces_py.domain.pack_vessels`'s for a row (no role).

State lives in float64 arrays that :class:`EncounterLog` owns and exposes through
properties; the column layouts are the ``S_*``, ``V_*``, ``I_*`` and ``P_*`` constants.
Events are flagged per vessel (``EV_RED``, ``EV_COLLISION``) and per island (``EV_MARGIN``,
``EV_GROUNDING``); the caller turns flags into event records in the Python code's order.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py._jit import njit
from usv_interfaces_py.domain import N_VESSEL_COLS, zone_at

# scalar state S
(S_TIME, S_ENERGY, S_DISTANCE, S_HAS_XY, S_PX, S_PY, S_HAS_YAW, S_PYAW, S_ABS_DYAW, S_STOP,
 S_SUM_PICI, S_RED_ENTRIES, S_RED_TIME, S_COLLISIONS, S_COLLISION_TIME, S_STATIC_CONTACTS,
 S_GROUNDINGS, S_GROUNDING_TIME, S_MARGINS, S_MARGIN_TIME, S_REACHED, S_TRAVEL_TIME,
 S_EXACT_TESTS) = range(23)
N_S = 23
# per-vessel state V (one row per vessel id, in the log's id order)
(V_ZONE, V_ZT0, V_ZT1, V_ZT2, V_ZT3, V_MIN_D, V_CENTRE_M, V_CENTRE_T, V_HULL_M, V_HULL_T,
 V_COLLIDING, V_HAS_REF, V_REF_H, V_REF_DX, V_REF_DY, V_REF_YAW, V_REF_VH, V_REF_VL,
 V_REF_VB) = range(19)
N_V = 19
# per-island state I
I_CONTACT, I_GROUNDED, I_MARGIN = range(3)
N_I = 3
# parameters P
(P_T_SAMPLE, P_R_MIN, P_DISLIMIT, P_USV_SD, P_SIDE_RATIO, P_TIME_MARGIN, P_BLUE2, P_GREEN2,
 P_GREEN_SCALE, P_PZ0, P_PZ1, P_PZ2, P_PZ3, P_GOAL_X, P_GOAL_Y, P_GOAL_TOL, P_USV_L, P_USV_B,
 P_HALF_DIAG, P_STOP_SPEED) = range(20)
N_P = 20

EV_RED, EV_COLLISION = 1, 2  # vessel flags
EV_MARGIN, EV_GROUNDING = 1, 2  # island flags

_DBL_MIN = 2.2250738585072014e-308
_TAU = 2.0 * math.pi
_RAD2DEG = 180.0 / math.pi  # CPython's math.degrees multiplies by this
_ZONE_TAGS = np.array([3.0, 2.0, 1.0])  # red, blue, green: zone_at then returns the zone


@njit
def _two_prod(x, y):
    """(x * y rounded, its exact error): Dekker's product (= fma(x, y, -x * y))."""
    z = x * y
    t = x * 134217729.0
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    return z, ((xh * yh - z) + xh * yl + xl * yh) + xl * yl


@njit
def py_hypot(a, b):
    """CPython's ``math.hypot(a, b)``, bit for bit (``vector_norm`` of mathmodule.c)."""
    a = abs(a)
    b = abs(b)
    mx = a if a > b else b
    if math.isinf(mx):
        return mx
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if mx == 0.0:
        return mx
    _, e = math.frexp(mx)
    if e < -1023:
        return _DBL_MIN * py_hypot(a / _DBL_MIN, b / _DBL_MIN)
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    x = a * scale
    hi, lo = _two_prod(x, x)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    x = b * scale
    hi, lo = _two_prod(x, x)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_prod(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return h / scale


@njit
def py_remainder(x, y):
    """IEEE 754 remainder of finite x by finite y != 0 (CPython's ``m_remainder``)."""
    absx = abs(x)
    absy = abs(y)
    m = np.fmod(absx, absy)
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * np.fmod(0.5 * (absx - m), absy)
    return math.copysign(1.0, x) * r


@njit
def rect_rect_distance_1(ax, ay, ah, al, ab, bx, by, bh, bl, bb):
    """``hulls._rect_rect_distance_1``, compiled (same operations)."""
    dx, dy = bx - ax, by - ay
    ca, sa, cb, sb = math.cos(ah), math.sin(ah), math.cos(bh), math.sin(bh)
    la, ba, lb, bb = 0.5 * al, 0.5 * ab, 0.5 * bl, 0.5 * bb
    tax, tay = dx * ca + dy * sa, dy * ca - dx * sa
    tbx, tby = -(dx * cb + dy * sb), dx * sb - dy * cb
    c, s = ca * cb + sa * sb, ca * sb - sa * cb
    ac, as_ = abs(c), abs(s)
    if (abs(tax) <= la + lb * ac + bb * as_ and abs(tay) <= ba + lb * as_ + bb * ac
            and abs(tbx) <= lb + la * ac + ba * as_ and abs(tby) <= bb + la * as_ + ba * ac):
        return 0.0
    best = math.inf
    for k in range(2):
        if k == 0:
            tx, ty, cc, ss, l1, b1, l2, b2 = tbx, tby, c, -s, la, ba, lb, bb
        else:
            tx, ty, cc, ss, l1, b1, l2, b2 = tax, tay, c, s, lb, bb, la, ba
        ux, uy, wx, wy = l1 * cc, l1 * ss, -b1 * ss, b1 * cc
        for q in range(4):
            if q == 0:
                px, py = tx + ux + wx, ty + uy + wy
            elif q == 1:
                px, py = tx - ux + wx, ty - uy + wy
            elif q == 2:
                px, py = tx - ux - wx, ty - uy - wy
            else:
                px, py = tx + ux - wx, ty + uy - wy
            ex, ey = abs(px) - l2, abs(py) - b2
            d = py_hypot(ex if ex > 0.0 else 0.0, ey if ey > 0.0 else 0.0)
            if d < best:
                best = d
    return best


@njit
def _rect_circle_distance_1(x, y, c, s, half_length, half_beam, cx, cy, radius):
    dx, dy = cx - x, cy - y
    ex, ey = abs(dx * c + dy * s) - half_length, abs(dy * c - dx * s) - half_beam
    d = py_hypot(ex if ex > 0.0 else 0.0, ey if ey > 0.0 else 0.0) - radius
    return d if d > 0.0 else 0.0


@njit
def _zone(dx, dy, heading, speed, length, beam, P, packed):
    """``encounter.zone_of``: pack_vessels of one row at the origin, then zone_at."""
    vt = speed * P[P_T_SAMPLE]
    dislimit, r_min, usv_sd = P[P_DISLIMIT], P[P_R_MIN], P[P_USV_SD]
    r_fore = vt if vt < dislimit else 2.0 * dislimit - vt
    sd_fore = r_fore if r_fore >= r_min else r_min
    sd_stern = vt if vt < dislimit else r_min
    side = min(max(P[P_SIDE_RATIO] * vt, r_min), dislimit)
    fore = sd_fore + 0.5 * length + usv_sd
    stern = sd_stern + 0.5 * length + usv_sd
    side = side + 0.5 * beam + usv_sd
    slip = abs(speed) * P[P_TIME_MARGIN]
    fore = fore + 0.0 + slip
    stern = stern + 0.0 + slip
    side = side + 0.0
    a, c, b = 0.5 * (fore + stern), 0.5 * (fore - stern), side
    reach = P[P_GREEN_SCALE] * (a if a >= b else b) + abs(c)
    ch, sh = math.cos(heading), math.sin(heading)
    packed[0, 0] = 0.0 + 0.0 * sh
    packed[0, 1] = 0.0 - 0.0 * ch
    packed[0, 2] = speed * ch
    packed[0, 3] = speed * sh
    packed[0, 4] = ch
    packed[0, 5] = sh
    packed[0, 6] = a
    packed[0, 7] = c
    packed[0, 8] = b
    packed[0, 9] = reach * reach
    packed[0, 10] = reach
    packed[0, 11] = abs(speed)
    _, tag = zone_at(dx, dy, 0.0, packed, _ZONE_TAGS, P[P_BLUE2], P[P_GREEN2])
    return int(round(tag))


@njit
def judge_step(dt, t, x, y, yaw, speed, energy, rows, ids, S, V, static, I, P, vflags,
               iflags):
    """One step of judging (``EncounterLog.update``). Returns the number of flagged events
    (vessel flags in ``vflags`` by row, island flags in ``iflags``), or -1 - i when row i's
    id is not one of ``ids`` (the state is then partly updated, as the Python raised)."""
    if S[S_REACHED] != 0.0:
        return 0
    S[S_TIME] = t
    S[S_ENERGY] = energy
    if S[S_HAS_XY] != 0.0:
        S[S_DISTANCE] += py_hypot(x - S[S_PX], y - S[S_PY])
    S[S_HAS_XY] = 1.0
    S[S_PX] = x
    S[S_PY] = y
    if S[S_HAS_YAW] != 0.0:
        d = math.atan2(math.sin(yaw - S[S_PYAW]), math.cos(yaw - S[S_PYAW]))
        S[S_ABS_DYAW] += abs(d * _RAD2DEG)
    S[S_HAS_YAW] = 1.0
    S[S_PYAW] = yaw
    if speed < P[P_STOP_SPEED]:
        S[S_STOP] += dt
    n_events = 0
    # -- vessels (EncounterLog._vessels)
    n = rows.shape[0]
    if n:
        packed = np.empty((1, N_VESSEL_COLS))
        hd_usv = P[P_HALF_DIAG]
        in_red = False
        colliding = False
        for r in range(n):
            vflags[r] = 0
            vid = rows[r, 0]
            i = -1
            for j in range(ids.shape[0]):
                if ids[j] == vid:
                    i = j
                    break
            if i < 0:
                return -1 - r
            vx, vy, vh, vs, vl, vb = (rows[r, 1], rows[r, 2], rows[r, 5], rows[r, 6],
                                      rows[r, 7], rows[r, 8])
            dx, dy = x - vx, y - vy
            d = py_hypot(dx, dy)
            if d < V[i, V_MIN_D]:
                V[i, V_MIN_D] = d
            zone = _zone(dx, dy, vh, vs, vl, vb, P, packed)
            if zone == 3:
                in_red = True
                if V[i, V_ZONE] != 3.0:
                    S[S_RED_ENTRIES] += 1.0
                    vflags[r] |= EV_RED
                    n_events += 1
            V[i, V_ZONE] = zone
            V[i, V_ZT0 + zone] += dt
            S[S_SUM_PICI] += P[P_PZ0 + zone] * dt
            if d < V[i, V_CENTRE_M]:
                V[i, V_CENTRE_M] = d
                V[i, V_CENTRE_T] = t
            hd_v = 0.5 * py_hypot(vl, vb)
            lower = d - hd_usv - hd_v
            if V[i, V_HAS_REF] != 0.0 and V[i, V_REF_VL] == vl and V[i, V_REF_VB] == vb:
                moved = (py_hypot(dx - V[i, V_REF_DX], dy - V[i, V_REF_DY])
                         + hd_usv * abs(py_remainder(yaw - V[i, V_REF_YAW], _TAU))
                         + hd_v * abs(py_remainder(vh - V[i, V_REF_VH], _TAU)))
                alt = V[i, V_REF_H] - moved
                if not (lower >= alt):  # Python's max(lower, alt)
                    lower = alt
            hit = False
            if lower <= 0.0 or lower < V[i, V_HULL_M]:
                h = rect_rect_distance_1(x, y, yaw, P[P_USV_L], P[P_USV_B], vx, vy, vh, vl, vb)
                S[S_EXACT_TESTS] += 1.0
                V[i, V_HAS_REF] = 1.0
                V[i, V_REF_H] = h
                V[i, V_REF_DX] = dx
                V[i, V_REF_DY] = dy
                V[i, V_REF_YAW] = yaw
                V[i, V_REF_VH] = vh
                V[i, V_REF_VL] = vl
                V[i, V_REF_VB] = vb
                if h < V[i, V_HULL_M]:
                    V[i, V_HULL_M] = h
                    V[i, V_HULL_T] = t
                hit = h <= 0.0
            if hit:
                colliding = True
                if V[i, V_COLLIDING] == 0.0:
                    S[S_COLLISIONS] += 1.0
                    vflags[r] |= EV_COLLISION
                    n_events += 1
            V[i, V_COLLIDING] = 1.0 if hit else 0.0
        if in_red:
            S[S_RED_TIME] += dt
        if colliding:
            S[S_COLLISION_TIME] += dt
    # -- islands (EncounterLog._islands)
    m = static.shape[0]
    if m:
        sd = P[P_USV_SD]
        c, s = math.cos(yaw), math.sin(yaw)
        hl, hb = 0.5 * P[P_USV_L], 0.5 * P[P_USV_B]
        any_grounded = False
        any_margin = False
        for j in range(m):
            iflags[j] = 0
            d = math.hypot(static[j, 0] - x, static[j, 1] - y)  # np.hypot: the C library's
            inside = d <= static[j, 2] + sd
            if inside and I[j, I_CONTACT] == 0.0:
                S[S_STATIC_CONTACTS] += 1.0
            I[j, I_CONTACT] = 1.0 if inside else 0.0
            grounded = in_margin = False
            if d - static[j, 2] < P[P_HALF_DIAG] + sd:
                clear = _rect_circle_distance_1(x, y, c, s, hl, hb, static[j, 0],
                                                static[j, 1], static[j, 2])
                if clear < sd:
                    in_margin = True
                    if clear <= 0.0:
                        grounded = True
            if in_margin and I[j, I_MARGIN] == 0.0:
                S[S_MARGINS] += 1.0
                iflags[j] |= EV_MARGIN
                n_events += 1
            if grounded and I[j, I_GROUNDED] == 0.0:
                S[S_GROUNDINGS] += 1.0
                iflags[j] |= EV_GROUNDING
                n_events += 1
            I[j, I_GROUNDED] = 1.0 if grounded else 0.0
            I[j, I_MARGIN] = 1.0 if in_margin else 0.0
            any_grounded = any_grounded or grounded
            any_margin = any_margin or in_margin
        if any_grounded:
            S[S_GROUNDING_TIME] += dt
        if any_margin:
            S[S_MARGIN_TIME] += dt
    if py_hypot(x - P[P_GOAL_X], y - P[P_GOAL_Y]) <= P[P_GOAL_TOL]:
        S[S_REACHED] = 1.0
        S[S_TRAVEL_TIME] = t
    return n_events
