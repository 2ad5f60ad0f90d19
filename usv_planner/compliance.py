"""The rules checked on the plan before it is flown (SPEC §8): predicted hard COLREG flags
and a rule-keeping manoeuvre when the plan would raise one.

ROS-free. The roles (:mod:`usv_planner.colregs`) shape the optimizer's domains and guards;
they make a compliant plan cheap, not certain: on random worlds the plans crossed give-way
vessels' tracks 2-5 km ahead of their bows (beyond any domain's reach), passed head-on
vessels starboard to starboard where their encounter began inside the close stage (the
symmetric domain: either side costs the same), and turned to port first. So, before a
plan is flown, :func:`predicted_flags` judges its track against every vessel the USV has a
head-on, crossing give-way or crossing stand-on role for, and every other vessel within
``stage1_m`` it would come within ``risk_cpa_m`` of within :data:`UNROLED_CPA_S`, the
vessels at constant velocity (the planner's prediction), with the judge's hard flags
(``usv_sim.colregs_judge``, the same definitions from the USV's side), up to the predicted
CPA:

* ``sts``: a head-on vessel on the USV's starboard side at the predicted CPA;
* ``port_first``: head-on or give-way, the USV's first course change of ``detectable_deg``
  or more from the encounter's reference course (the USV's when the vessel came within
  ``stage1_m``, the judge's) is to port, while no such change has been seen yet
  (:class:`Compliance` keeps the side of the first);
* ``ahead``: give-way, the track crosses the vessel's track line ahead of its bow;
* ``stand_on_port``: crossing stand-on, the course is ``stand_on_port_deg`` less
  :data:`HULL_SWING_DEG` or more to port of the reference while the range is within
  ``stage2_m``, the vessel on the USV's port side, or there comes back from starboard of
  the reference nearer than :data:`STAND_ON_RETURN_DEG` to it (by more than
  :data:`STAND_ON_STEP_DEG` from the USV's heading now: the hull swings past a return).

The course of a track is the chord over :data:`CHORD_S` (a grid plan's legs zigzag 18-27
deg about the course it makes good; the hull, on its autopilot, flies the chord). When the
plan would raise a flag, :func:`rule_keeping_manoeuvre` picks, from a fan of constant
courses (every :data:`COURSE_STEP_DEG` of the compass, the encounters' reference courses
and the present heading) at the plan's speed and half of it, the one closest to the plan's
own course (halving the speed counts :data:`SPEED_COST`) that raises none (a first
alteration to port counted from :data:`HULL_SWING_DEG` less than the judge's: a fan course
9 deg to port of the reference, random world 3, was flown 18 deg to port) and keeps out of
the vessels' red zones (:data:`ROOM`) and off the islands' margins over
:data:`usv_planner.emergency.HORIZON_S`; with none such, the plan stays (safety before
seamanship; taking the manoeuvre with the fewest flags instead turned a USV that gave way
by stopping among six vessels at the start of random world 51 into five first alterations
to port). The fan's courses are absolute, so the replans that follow, each checking the
optimizer's new plan, hold one course until the plan from where the USV then is keeps the
rules on its own (SB-MPC's scenario set, SPEC §8, over the paper's plan).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_interfaces_py.colregs import GIVE_WAY, HEAD_ON, STAND_ON, ColregParams, wrap_pi

from .emergency import HORIZON_S, STEP_S, _grounds, _packed, _room, _trajectory

__all__ = ['Compliance', 'Watch', 'predicted_flags', 'rule_keeping_manoeuvre', 'CHORD_S',
           'COURSE_STEP_DEG', 'SLOWER', 'SPEED_COST', 'JUDGED_S', 'CHECKED_KINDS', 'ROOM',
           'HULL_SWING_DEG', 'UNROLED_CPA_S', 'STAND_ON_RETURN_DEG', 'STAND_ON_STEP_DEG']

#: [s] the chord a track's course is measured over
CHORD_S = 60.0
#: [s] how far ahead a track is judged (to the CPA of vessels up to about 4 km off)
JUDGED_S = 900.0
#: [deg] the spacing of the fan's courses
COURSE_STEP_DEG = 15.0
#: the fan's speeds as fractions of the plan's (1 and these)
SLOWER = (0.5,)
#: what halving the speed costs against a course change, in units of 180 deg
SPEED_COST = 0.25
#: the least room the fan's manoeuvre keeps from every vessel's red zone over the horizon
#: (squared normalised distance, :func:`usv_planner.emergency._room`: 1.5 x the ellipse)
ROOM = 2.25
#: [deg] how far the hull's heading swings past the planned course (the autopilot slowing
#: from 5 to 2.5 m/s: three_ships_v2p5, a plan 10 deg to port of the stand-on reference
#: flown 19 deg to port); the stand-on's port turn is flagged this much sooner, and so is
#: a first alteration to port on the fan's courses
HULL_SWING_DEG = 7.5
#: [deg] in the close stage, with the vessel on its port side, a stand-on steering to
#: starboard of its reference course comes back towards it no nearer than this, and by
#: at most :data:`STAND_ON_STEP_DEG` from where it heads now: the hull swings 11-14 deg
#: past a turn's new course (bench_tracking.py section 8), 19-33 deg in the suite's
#: returns to the reference (three_ships_v2p5, crossing_port_v5), past the judge's 15 deg
STAND_ON_RETURN_DEG = 20.0
#: [deg] see :data:`STAND_ON_RETURN_DEG`
STAND_ON_STEP_DEG = 5.0
#: [s] a vessel without a role is judged only when the plan's CPA with it is this near:
#: a stand-on encounter just over may not be past the CPA the USV will fly
#: (three_ships_v2p5: 120 s later), but a vessel on a course near the USV's keeps its CPA
#: ahead for long (imazu_17: held north 1,700 s for a stand-on encounter over, the goal
#: not reached in 6 of 8 seeds)
UNROLED_CPA_S = 300.0
#: the encounter kinds whose flags are checked
CHECKED_KINDS = (HEAD_ON, GIVE_WAY, STAND_ON)


@dataclass(frozen=True)
class Watch:
    """One encounter as checked: the vessel at (x, y) [m] at ``stamp_s`` [s] moving
    (vx, vy) [m/s], the encounter ``kind``, its reference ``course`` [rad], and ``first``:
    the side of the USV's first alteration already seen ('port', 'starboard' or None)."""

    vessel: int
    kind: str
    course: float
    x: float
    y: float
    vx: float
    vy: float
    stamp_s: float
    first: str | None = None
    #: a vessel within stage 1 the USV has no role for: flagged only when the track comes
    #: within ``risk_cpa_m`` of it (the judge's risk of collision)
    unless_clear: bool = False


def _samples(rows: np.ndarray, now_s: float) -> np.ndarray:
    """``(t, x, y)`` every :data:`STEP_S` from ``now_s`` over :data:`JUDGED_S` plus a chord
    (the USV held at the track's end after it)."""
    ts = now_s + np.arange(0.0, JUDGED_S + CHORD_S + STEP_S / 2, STEP_S)
    return np.column_stack([ts, np.interp(ts, rows[:, 0], rows[:, 1]),
                            np.interp(ts, rows[:, 0], rows[:, 2])])


def predicted_flags(rows, now_s: float, watches, params: ColregParams = ColregParams(), *,
                    swing_deg: float = 0.0, heading: float | None = None,
                    position: tuple[float, float] | None = None) -> dict[int, list[str]]:
    """The hard flags the track ``rows`` ``(t [s], x, y [m], heading [rad], ...)`` from
    ``now_s`` would raise (module docstring), ``{vessel: [codes]}`` for the watches that
    raise any; a first alteration to port is flagged from ``detectable_deg`` less
    ``swing_deg``. Where the track stands still its course is its heading (a stopped USV
    still has a side the vessel passes on). ``heading`` [rad]: the USV's now (default: the
    track's first course), from which a stand-on's turn is measured
    (:data:`STAND_ON_RETURN_DEG`). ``position`` (x, y) [m]: the USV's now, when off the
    track: the offset closes linearly over :data:`CHORD_S` (the autopilot steers back onto
    the line, up to 10 deg across it), so the first chords are the course the hull flies."""
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2 or len(rows) < 2:
        return {}
    p = params
    s = _samples(rows, float(now_s))
    lag = int(round(CHORD_S / STEP_S))
    if position is not None:
        fade = np.clip(1.0 - (s[:, 0] - s[0, 0]) / CHORD_S, 0.0, 1.0)
        s[:, 1] += (float(position[0]) - s[0, 1]) * fade
        s[:, 2] += (float(position[1]) - s[0, 2]) * fade
    n = len(s) - lag
    t, x, y = s[:n, 0], s[:n, 1], s[:n, 2]
    dx, dy = s[lag:, 1] - x, s[lag:, 2] - y
    moving = np.hypot(dx, dy) > 1.0
    course = np.arctan2(dy, dx)
    if rows.shape[1] > 3 and not moving.all():
        course = np.where(moving, course, np.interp(t, rows[:, 0], np.unwrap(rows[:, 3])))
    port_deg = p.detectable_deg - swing_deg
    now = float(course[0]) if heading is None else float(heading)
    out: dict[int, list[str]] = {}
    for w in watches:
        vx_t = w.x + w.vx * (t - w.stamp_s)
        vy_t = w.y + w.vy * (t - w.stamp_s)
        rx, ry = vx_t - x, vy_t - y
        rng = np.hypot(rx, ry)
        k = int(np.argmin(rng))
        if k == 0:  # the CPA is now or past
            continue
        if w.unless_clear and (rng[k] >= p.risk_cpa_m or t[k] - t[0] > UNROLED_CPA_S):
            continue
        # starboard-positive course change from the reference (ENU yaw is counter-clockwise)
        stbd = -np.degrees(np.angle(np.exp(1j * (course - w.course))))
        stbd = np.where(moving, stbd, 0.0)
        # the vessel's bearing from the course: on the starboard side when negative
        side = np.angle(np.exp(1j * (np.arctan2(ry, rx) - course)))
        flags = []
        if w.kind == HEAD_ON and side[k] < 0.0:
            flags.append('sts')
        if w.kind in (HEAD_ON, GIVE_WAY) and w.first is None:
            alt = np.flatnonzero((stbd[:k + 1] >= p.detectable_deg)
                                 | (stbd[:k + 1] <= -port_deg))
            if alt.size and stbd[alt[0]] < 0.0:
                flags.append('port_first')
        if w.kind == GIVE_WAY:
            h = math.atan2(w.vy, w.vx)
            ch, sh = math.cos(h), math.sin(h)
            along = -rx * ch - ry * sh
            lateral = rx * sh - ry * ch
            flips = np.flatnonzero(np.sign(lateral[1:]) * np.sign(lateral[:-1]) < 0)
            if flips.size:
                i = int(flips[0])
                f = lateral[i] / (lateral[i] - lateral[i + 1])
                if along[i] + f * (along[i + 1] - along[i]) > 0.0:
                    flags.append('ahead')
        if w.kind == STAND_ON:
            close = (rng[:k + 1] <= p.stage2_m) & (side[:k + 1] > 0.0) & moving[:k + 1]
            # back towards the reference no further than STAND_ON_RETURN_DEG off it, nor
            # more than STAND_ON_STEP_DEG beyond where the USV heads now
            floor = min(-math.degrees(wrap_pi(now - w.course)), STAND_ON_RETURN_DEG)
            port = ((-stbd[:k + 1] >= p.stand_on_port_deg - HULL_SWING_DEG)
                    | (stbd[:k + 1] < floor - STAND_ON_STEP_DEG))
            if np.any(close & port):
                flags.append('stand_on_port')
        if flags:
            out[w.vessel] = flags
    return out


def rule_keeping_manoeuvre(scenario, state, now_s: float, vessels_s: float, watches, *,
                           plan_course: float, plan_speed: float, turn_radius_m: float,
                           margin_m: float = 0.0, params: ColregParams = ColregParams()):
    """``(rows, course [rad], speed [m/s])`` of the fan's manoeuvre (module docstring) for
    the USV in ``state`` ``[x, y, yaw, u, ...]`` at ``now_s`` [s] among ``scenario``'s
    vessels (their positions at ``vessels_s`` [s]), rows ``(t, x, y, heading, speed)``
    stamped from ``now_s`` over :data:`~usv_planner.emergency.HORIZON_S`; None when every
    course raises a flag or runs into a red zone or an island's margin."""
    st = np.asarray(state, dtype=np.float64).reshape(-1)
    if st.size < 4 or not np.all(np.isfinite(st[:4])):
        return None
    x, y, yaw, u = (float(q) for q in st[:4])
    packed = _packed(scenario)
    rate = 1.0 / max(float(turn_radius_m), 1.0)
    n_judged = int(round((JUDGED_S + CHORD_S) / STEP_S))
    n_clear = int(round(HORIZON_S / STEP_S))
    dt0 = float(now_s) - float(vessels_s)
    speed0 = max(float(plan_speed), 0.5)
    best, best_cost = None, math.inf
    # the compass every COURSE_STEP_DEG, the encounters' reference courses (a stand-on
    # keeps its course) and the present heading
    courses = [math.radians(k * COURSE_STEP_DEG)
               for k in range(int(round(360.0 / COURSE_STEP_DEG)))]
    courses += [w.course for w in watches] + [yaw]
    for course in courses:
        dev = abs(math.degrees(wrap_pi(course - plan_course))) / 180.0
        for frac in (1.0, *SLOWER):
            cost = dev + SPEED_COST * (1.0 - frac) / 0.5
            if cost >= best_cost:
                continue
            speed = speed0 * frac
            rows = _trajectory(x, y, yaw, u, course, speed, rate, n_judged)
            rows[:, 0] += float(now_s)
            # the hull swings past a course it turns to: none of the fan's is near port
            if predicted_flags(rows, now_s, watches, params, swing_deg=HULL_SWING_DEG,
                               heading=yaw):
                continue
            short = rows[:n_clear + 1]
            if packed.shape[0] and float(np.min(_room(short, packed, dt0 - now_s))) <= ROOM:
                continue
            if _grounds(short, scenario, margin_m):
                continue
            best, best_cost = (short, course, speed), cost
    return best


class Compliance:
    """The check and its memory across replans (module docstring): :meth:`watches` from
    the role keeper's encounters and the tracks, keeping the side of the USV's first
    alteration per encounter."""

    def __init__(self, params: ColregParams = ColregParams()) -> None:
        self.params = params
        self._first: dict[tuple[int, float], str] = {}

    def watches(self, encounters: dict, state, tracks, stamp_s: float,
                entry: dict | None = None) -> list[Watch]:
        """One :class:`Watch` per checked encounter with a track, the side of the first
        alteration updated from the USV's heading in ``state``. The reference course is the
        USV's when the vessel came within ``stage1_m`` (``entry``: the role keeper's
        ``{vessel: (kind, course, ...)}``), the judge's, else the encounter's own."""
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        if tracks is None or st.size < 3:
            return []
        arr = np.asarray(tracks, dtype=np.float64).reshape(-1, 7)
        by_id = {int(r[6]): r for r in arr if np.all(np.isfinite(r))}
        yaw = float(st[2])
        live = set()
        out = []
        for vid, enc in encounters.items():
            if enc.kind not in CHECKED_KINDS or vid not in by_id:
                continue
            key = (vid, enc.start_s)
            live.add(key)
            ref = float(entry[vid][1]) if entry and vid in entry else float(enc.course)
            side = self._altered(yaw, ref)
            if key not in self._first and side is not None:
                self._first[key] = side
            tx, ty, tvx, tvy = (float(v) for v in by_id[vid][:4])
            out.append(Watch(vid, enc.kind, ref, tx, ty, tvx, tvy,
                             float(stamp_s), self._first.get(key)))
        for vid, (kind, course, *_rest) in (entry or {}).items():
            if vid in encounters or kind not in CHECKED_KINDS or vid not in by_id:
                continue
            tx, ty, tvx, tvy = (float(v) for v in by_id[vid][:4])
            out.append(Watch(vid, kind, float(course), tx, ty, tvx, tvy, float(stamp_s),
                             self._altered(yaw, float(course)), unless_clear=True))
        for key in list(self._first):
            if key not in live:
                del self._first[key]
        return out

    def _altered(self, yaw: float, ref: float) -> str | None:
        """The side the heading ``yaw`` is altered to from the course ``ref`` [rad]
        ('starboard' / 'port'), None below ``detectable_deg``."""
        change = -math.degrees(wrap_pi(yaw - ref))  # starboard positive
        if abs(change) < self.params.detectable_deg:
            return None
        return 'starboard' if change > 0 else 'port'
