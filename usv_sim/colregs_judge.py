"""COLREG judging of a simulated run (SPEC §8), from the simulation's own (true) states.

:class:`ColregJudge` samples the USV and every vessel at ``sample_s`` (1 s) and, at the end,
evaluates each encounter once (:meth:`ColregJudge.evaluate`):

* **Start and classification.** An encounter with a vessel starts at the first sample where
  the centre range is at most ``stage1_m`` (at t = 0 when it already is) and is classified
  there with :func:`usv_interfaces_py.colregs.classify` (the USV's view: head-on, crossing
  give-way, crossing stand-on, overtaking, overtaken). It ends once past its closest point
  of approach with the range above ``stage1_m`` again, or at the end of the run.
* **Risk of collision**: the constant-velocity CPA predicted at the start, or the actual CPA,
  closer than ``risk_cpa_m`` (1 km). Violations and rule scores count only where there is
  risk; every encounter is listed.
* **Hard violations** (PSB-MPC's flags, SPEC §8): ``sts`` -- head-on passed starboard to
  starboard (the vessel on the USV's starboard side at CPA); ``port_first`` -- head-on or
  give-way crossing whose first alteration of course (>= ``detectable_deg`` from the course at
  the start, before CPA) is to port; ``ahead`` -- give-way crossing that crossed the vessel's
  track line ahead of its bow; ``stand_on_port`` -- crossing stand-on heading
  ``stand_on_port_deg`` or more to port of the course it had at the start of the encounter,
  at any time from the start of the close stage to CPA while the vessel is on its port side
  (Rule 17(c); coming back to that course after a starboard turn for another vessel is no
  port turn).
* **Rule scores** in [0, 1], our reading of Hagen et al. 2023 (Ocean Engineering 115991; SPEC
  §8) with the ranges of :class:`usv_interfaces_py.colregs.ColregParams`:
  range score ``S_r`` of the hull-to-hull CPA distance (1 at or beyond ``preferred_m``, 0.8 at
  ``minimum_m``, 0.5 at ``near_miss_m``, 0 at ``collision_m``, linear between); pose score
  ``S_theta`` at CPA from the contact angle (the USV seen from the vessel's bow) and the
  relative bearing (the vessel seen from the USV's bow): passing abeam or astern scores 1,
  bow to bow 0; safety ``S = (1 - S_r) S_theta + S_r`` (0 when ``S_r`` is 0).
  Rule 8 ``S8 = S_apparent (1 - P_delay)`` for the give-way kinds, where ``S_apparent = 1 -
  P_course P_speed`` (course *or* speed suffices, Rule 8(b)), ``P_course`` = 1 below
  ``detectable_deg`` of course change before CPA, 0 from ``apparent_deg`` (1 - x^2 between),
  ``P_speed`` the same for the relative speed reduction, and ``P_delay`` = 0 when the first
  detectable manoeuvre came before the close stage (range >= ``stage2_m``), or within
  ``react_s`` of the start of an encounter that began inside it, rising linearly to 1 at
  ``stage3_m`` (1 with no manoeuvre). ``S16 = S S_apparent (1 - P_delay)``;
  head-on ``S14 = (1 - 0.4 P_nsb - 0.6 P_sts)(1 - P_course)(1 - P_delay)`` (``P_nsb`` = the
  starboard part of the course change not apparent, ``P_sts`` = 1 for starboard to
  starboard); crossing ``S15 = S16 - 0.5 P_ahead``; overtaking ``S13 = S16 - 0.3 P_ahead``
  (crossing its bow within ``stage3_m``); stand-on ``S17 = S (1 - P_hold)(1 - P_port)``,
  ``P_hold`` = half the course and half the speed change made before the close stage (0 below
  detectable, 1 from apparent) and ``P_port`` = 1 for a port turn in a crossing. ``score`` is
  the encounter's own rule: S14, S15, S17 (stand-on), S13 (overtaking) or S17 (overtaken).
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py.colregs import (GIVE_WAY, GIVE_WAY_KINDS, HEAD_ON, OVERTAKING,
                                       STAND_ON, ColregParams, classify, cpa, relative_bearing)
from usv_interfaces_py.tracks import VesselState as S

from .encounter import footprint, rect_rect_distance

__all__ = ['ColregJudge', 'VIOLATIONS', 'range_score', 'pose_score', 'count_violations']

#: hard violation codes (module docstring)
VIOLATIONS = ('sts', 'port_first', 'ahead', 'stand_on_port')


def _unit(v: float) -> float:
    return float(min(max(v, 0.0), 1.0))


def range_score(d: float, p: ColregParams) -> float:
    """``S_r`` of a hull-to-hull CPA distance ``d`` [m] (module docstring)."""
    pts = ((p.collision_m, 0.0), (p.near_miss_m, 0.5), (p.minimum_m, 0.8), (p.preferred_m, 1.0))
    if d >= pts[-1][0]:
        return 1.0
    if d <= pts[0][0]:
        return 0.0
    for (d0, s0), (d1, s1) in zip(pts, pts[1:]):
        if d <= d1:
            return s0 + (s1 - s0) * (d - d0) / (d1 - d0)
    return 1.0  # unreachable


def pose_score(contact_deg: float, bearing_deg: float) -> float:
    """``S_theta`` at CPA: ``contact_deg`` the USV's bearing from the vessel's bow,
    ``bearing_deg`` the vessel's from the USV's bow (both clockwise, any range): each term is
    0 dead ahead and 1 from abeam aft, the mean of the two."""
    def term(deg: float) -> float:
        a = math.radians(deg)
        c = math.cos(a)
        return 1.0 if c <= 0.0 else 1.0 - c
    return 0.5 * term(contact_deg) + 0.5 * term(bearing_deg)


def _non_apparent(value: float, detectable: float, apparent: float) -> float:
    value = abs(value)
    if value <= detectable:
        return 1.0
    if value >= apparent:
        return 0.0
    return _unit(1.0 - ((value - detectable) / (apparent - detectable)) ** 2)


def _action(value: float, detectable: float, apparent: float) -> float:
    value = abs(value)
    if value <= detectable:
        return 0.0
    return _unit((value - detectable) / (apparent - detectable))


def count_violations(encounters: list[dict]) -> int:
    """Encounters (of :meth:`ColregJudge.evaluate`) with at least one hard violation."""
    return sum(1 for e in encounters if e['violations'])


class ColregJudge:
    """Samples a run every ``sample_s`` [s] and judges its encounters (module docstring).

    Args:
        usv_length, usv_beam: the USV's hull [m] (for the hull-to-hull CPA distance).
        params: stage ranges, passing distances and thresholds (``ColregParams``).
    """

    def __init__(self, usv_length: float, usv_beam: float, *,
                 params: ColregParams = ColregParams(), sample_s: float = 1.0) -> None:
        self.params = params
        self.sample_s = float(sample_s)
        self.usv_length = float(usv_length)
        self.usv_beam = float(usv_beam)
        #: [s] the sim time from which the next offered state is kept
        self.next_s = -math.inf
        self._t: list[float] = []
        self._own: list[tuple] = []  # x, y, yaw, sog, vx, vy
        self._ves: list[np.ndarray] = []  # rows id, x, y, vx, vy, heading, speed, length, beam

    def update(self, t: float, x: float, y: float, yaw: float, vx: float, vy: float,
               vessels: np.ndarray) -> None:
        """Offer the state at sim time ``t`` [s]: USV position [m], yaw [rad], velocity over
        ground (vx, vy) [m/s, ENU]; ``vessels`` rows as ``Traffic.states``. Kept when
        ``sample_s`` has passed since the last sample kept."""
        if t < self.next_s:
            return
        self.next_s = t + self.sample_s - 1e-9
        self._t.append(float(t))
        self._own.append((float(x), float(y), float(yaw), math.hypot(vx, vy), float(vx),
                          float(vy)))
        self._ves.append(np.array(vessels, dtype=np.float64).reshape(-1, 9))

    # --- evaluation -------------------------------------------------------------------------
    def evaluate(self) -> list[dict]:
        """One dict per encounter, in order of start then vessel id (keys: ``vessel``,
        ``kind``, ``risk``, ``start_s``, ``start_range_m``, ``cpa_s``, ``cpa_m`` (centre),
        ``cpa_hull_m``, ``predicted_cpa_m``, ``passed`` ('port' / 'starboard': the side of the
        USV the vessel was on at CPA), ``crossed`` ('ahead' / 'astern' / None, with
        ``crossed_m`` along its track), ``first_alteration`` ('port' / 'starboard' / None,
        with ``first_alteration_range_m``), ``max_course_change_deg``, ``speed_reduction``,
        ``violations`` (codes of :data:`VIOLATIONS`), ``scores`` and ``score``)."""
        if not self._t:
            return []
        t = np.asarray(self._t)
        own = np.asarray(self._own)
        ids = sorted({int(i) for rows in self._ves for i in rows[:, S.ID]})
        out = []
        for vid in ids:
            rows = np.full((len(t), len(S)), np.nan)
            for k, r in enumerate(self._ves):
                hit = r[:, S.ID] == vid
                if hit.any():
                    rows[k] = r[hit][0]
            out.extend(self._encounters(vid, t, own, rows))
        out.sort(key=lambda e: (e['start_s'], e['vessel']))
        return out

    def _encounters(self, vid: int, t, own, ves) -> list[dict]:
        p = self.params
        present = np.isfinite(ves[:, S.X])
        rng = np.hypot(ves[:, S.X] - own[:, 0], ves[:, S.Y] - own[:, 1])
        rng[~present] = np.inf
        found = []
        k = 0
        n = len(t)
        while k < n:
            inside = np.flatnonzero(rng[k:] <= p.stage1_m)
            if inside.size == 0:
                break
            s = k + int(inside[0])
            e = s
            past = False
            while e + 1 < n and present[e + 1]:
                e += 1
                if rng[e] > rng[e - 1] + 1e-9:
                    past = True
                if past and rng[e] > p.stage1_m:
                    break
            found.append(self._judge(vid, t, own, ves, rng, s, e))
            k = e + 1
        return found

    def _judge(self, vid, t, own, ves, rng, s, e) -> dict:
        p = self.params
        ox, oy, oyaw, osog, ovx, ovy = own[s]
        _, tx, ty, tvx, tvy, thdg, tspd, tlen, tbeam = ves[s]
        kind = classify(ox, oy, oyaw, osog, tx, ty, thdg, tspd)
        tcpa, dcpa = cpa(ox, oy, ovx, ovy, tx, ty, tvx, tvy)
        pred = dcpa if tcpa > 0 else math.inf
        win = slice(s, e + 1)
        k = s + int(np.argmin(rng[win]))
        own_fp = footprint(own[win, 0], own[win, 1], own[win, 2], self.usv_length, self.usv_beam)
        ves_fp = footprint(ves[win, S.X], ves[win, S.Y], ves[win, S.HEADING], ves[win, S.LENGTH],
                           ves[win, S.BEAM])
        hull = np.maximum(rect_rect_distance(own_fp, ves_fp), 0.0)
        kh = s + int(np.argmin(hull))
        cpa_hull = float(hull[kh - s])
        risk = bool(pred < p.risk_cpa_m or rng[k] < p.risk_cpa_m)
        # course changes from the course at the start, starboard positive (ENU yaw is CCW)
        stbd = -np.degrees(np.angle(np.exp(1j * (own[s:k + 1, 2] - oyaw))))
        speeds = own[s:k + 1, 3]
        v0 = max(osog, 1e-9)
        moved = np.flatnonzero((np.abs(stbd) >= p.detectable_deg)
                               | (np.abs(speeds - osog) / v0 >= p.detectable_speed))
        turned = np.flatnonzero(np.abs(stbd) >= p.detectable_deg)
        first = None
        first_range = math.nan
        if turned.size:
            i = int(turned[0])
            first = 'starboard' if stbd[i] > 0 else 'port'
            first_range = float(rng[s + i])
        manoeuvre_range = float(rng[s + int(moved[0])]) if moved.size else -math.inf
        manoeuvre_after = float(t[s + int(moved[0])] - t[s]) if moved.size else math.inf
        max_change = float(np.max(np.abs(stbd))) if stbd.size else 0.0
        stbd_change = max(0.0, float(np.max(stbd))) if stbd.size else 0.0
        reduction = max(0.0, float(np.max(osog - speeds)) / v0) if speeds.size else 0.0
        # the side of the USV the vessel was on at CPA, and where the USV crossed its track
        beta = relative_bearing(own[k, 0], own[k, 1], own[k, 2], ves[k, S.X], ves[k, S.Y])
        contact = relative_bearing(ves[k, S.X], ves[k, S.Y], ves[k, S.HEADING], own[k, 0],
                                   own[k, 1])
        passed = 'starboard' if 0.0 < beta < 180.0 else 'port'
        crossed, crossed_m = self._crossing(own[win], ves[win])
        # the close stage: from the first sample at or inside stage2_m
        close = np.flatnonzero(rng[s:k + 1] <= p.stage2_m)
        c0 = s + int(close[0]) if close.size else None

        violations = []
        if risk:
            if kind == HEAD_ON and passed == 'starboard':
                violations.append('sts')
            if kind in (HEAD_ON, GIVE_WAY) and first == 'port':
                violations.append('port_first')
            if kind == GIVE_WAY and crossed == 'ahead':
                violations.append('ahead')
            if kind == STAND_ON and c0 is not None:
                port = -stbd[c0 - s:]  # to port of the course at the start
                # ... while the vessel is still on the USV's port side
                on_port = np.array([relative_bearing(*own[i, :3], ves[i, S.X], ves[i, S.Y])
                                    > 180.0 for i in range(c0, k + 1)], dtype=bool)
                if port.size and on_port.any() and \
                        float(np.max(port[on_port])) >= p.stand_on_port_deg:
                    violations.append('stand_on_port')
        # scores
        s_r = range_score(cpa_hull, p)
        s_theta = pose_score(contact, beta)
        safety = 0.0 if s_r <= 0.0 else _unit((1.0 - s_r) * s_theta + s_r)
        p_course = _non_apparent(max_change, p.detectable_deg, p.apparent_deg)
        p_speed = _non_apparent(reduction, p.detectable_speed, p.apparent_speed)
        apparent = _unit(1.0 - p_course * p_speed)
        if manoeuvre_range >= p.stage2_m or (rng[s] < p.stage2_m
                                             and manoeuvre_after <= p.react_s):
            p_delay = 0.0
        elif manoeuvre_range <= p.stage3_m:
            p_delay = 1.0
        else:
            p_delay = _unit((p.stage2_m - manoeuvre_range) / (p.stage2_m - p.stage3_m))
        s16 = _unit(safety * apparent * (1.0 - p_delay))
        scores: dict[str, float] = {'S_r': s_r, 'S_theta': s_theta, 'S': safety}
        if kind in GIVE_WAY_KINDS:
            scores.update(S8=_unit(apparent * (1.0 - p_delay)), S16=s16, P_delay=p_delay,
                          S_apparent=apparent)
        if kind == HEAD_ON:
            p_nsb = _non_apparent(stbd_change, p.detectable_deg, p.apparent_deg)
            p_sts = 1.0 if passed == 'starboard' else 0.0
            score = _unit((1.0 - 0.4 * p_nsb - 0.6 * p_sts) * (1.0 - p_course) * (1.0 - p_delay))
            scores['S14'] = score
        elif kind == GIVE_WAY:
            score = _unit(s16 - 0.5 * (1.0 if crossed == 'ahead' else 0.0))
            scores['S15'] = score
        elif kind == OVERTAKING:
            cut = crossed == 'ahead' and crossed_m is not None and crossed_m < p.stage3_m
            score = _unit(s16 - 0.3 * (1.0 if cut else 0.0))
            scores['S13'] = score
        else:  # stand-on: crossing or overtaken
            hold_end = c0 if c0 is not None else k
            seg = stbd[:hold_end - s + 1]
            spd = speeds[:hold_end - s + 1]
            p_hold = 0.5 * _action(float(np.max(np.abs(seg))) if seg.size else 0.0,
                                   p.detectable_deg, p.apparent_deg) \
                + 0.5 * _action(float(np.max(np.abs(spd - osog))) / v0 if spd.size else 0.0,
                                p.detectable_speed, p.apparent_speed)
            p_port = 1.0 if 'stand_on_port' in violations else 0.0
            score = _unit(safety * (1.0 - p_hold) * (1.0 - p_port))
            scores['S17'] = score
            scores['P_hold'] = p_hold
        return {
            'vessel': int(vid), 'kind': kind, 'risk': risk,
            'start_s': float(t[s]), 'start_range_m': float(rng[s]),
            'end_s': float(t[e]),
            'cpa_s': float(t[k]), 'cpa_m': float(rng[k]), 'cpa_hull_m': cpa_hull,
            'predicted_cpa_m': float(pred) if math.isfinite(pred) else None,
            'passed': passed, 'crossed': crossed, 'crossed_m': crossed_m,
            'first_alteration': first,
            'first_alteration_range_m': None if math.isnan(first_range) else first_range,
            'max_course_change_deg': max_change, 'speed_reduction': reduction,
            'violations': violations,
            'scores': {k_: float(v) for k_, v in scores.items()},
            'score': float(score) if risk else None,
        }

    @staticmethod
    def _crossing(own: np.ndarray, ves: np.ndarray) -> tuple[str | None, float | None]:
        """Where the USV first crossed the vessel's track line: ('ahead' | 'astern', the
        distance along its heading [m]) or (None, None)."""
        dx = own[:, 0] - ves[:, S.X]
        dy = own[:, 1] - ves[:, S.Y]
        ch, sh = np.cos(ves[:, S.HEADING]), np.sin(ves[:, S.HEADING])
        along = dx * ch + dy * sh
        lateral = -dx * sh + dy * ch
        sign = np.sign(lateral)
        flips = np.flatnonzero(sign[1:] * sign[:-1] < 0)
        if flips.size == 0:
            return None, None
        i = int(flips[0])
        f = lateral[i] / (lateral[i] - lateral[i + 1])
        a = float(along[i] + f * (along[i + 1] - along[i]))
        return ('ahead' if a > 0 else 'astern'), abs(a)
