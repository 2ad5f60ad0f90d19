"""COLREG geometry shared by the planner and the judge (SPEC §8): encounter classification,
closest point of approach, the stage ranges and the role-dependent planning domains.

Frames: ENU ``map`` [m], yaw [rad] counter-clockwise from +x. Bearings are nautical:
*relative bearing* ``beta`` of a target from an observer is measured clockwise from the
observer's bow in [0, 360) degrees, so 90 deg is abeam to starboard and 270 deg abeam to port.

**Classification** (:func:`classify`), from the observer's view, in this order:

* ``overtaking``: the observer is more than 22.5 deg abaft the target's beam (the target sees
  it at a relative bearing in [112.5, 247.5] deg, Rule 13(b)) and closes on it;
* ``overtaken``: the target is in that sector of the observer (it comes up from astern);
* ``head_on``: each sees the other within :data:`HEAD_ON_DEG` of its bow (reciprocal or nearly
  reciprocal courses, Rule 14; the field's head-on windows range from 13 to 30 deg, SPEC §8);
* ``crossing_give_way``: otherwise, the target on the observer's starboard side (beta in
  (0, 180)), Rule 15: the observer keeps out of the way and avoids crossing ahead;
* ``crossing_stand_on``: the target on the port side, Rule 17.

**Stages** (:class:`ColregParams`): NTNU's evaluator settings (``config/evaluator.yaml`` of
the SFI-AutoShip COLAV simulator: stage ranges 2500 / 1100 / 200 m, passing distances 190 /
100 / 50 / 30 m) scaled by :data:`RANGE_SCALE` = 2 for our ship: CyberShip II at 1:70 is an
88 m ship whose judged ship domains reach 300-450 m (SPEC §6), twice the NTNU evaluator's
minimum passing distance and more; the encounter suite starts its vessels 4-5 km off, inside
stage 1, so every encounter is classified at t = 0 or when it comes within range.

**Planning domains** (:func:`role_axes`): the planner gives each vessel's ship domain the
rules, as geometry the paper's objective already prices (the kernels see only a domain):
a give-way crossing vessel's domain reaches :data:`BOW_EXTENSION` x ``t_sample`` seconds of
its run further ahead of its bow (crossing ahead of it costs a long detour, passing astern does
not);
a head-on vessel's domain grows on its starboard side by :data:`HEAD_ON_STARBOARD_FACTOR`
times its side extent (starboard-to-starboard is the expensive side, port-to-port the cheap
one), and as :data:`ROLE_HEAD_ON_WIDE` to at least :data:`HEAD_ON_STARBOARD_REACH_M` from its
track (with the side extent alone, 300-480 m, the USV passed vessels fine on its starboard bow
starboard to starboard 0.6-1 km off, the judge's ``sts``, in 10 of the random worlds' 29
head-on encounters); a vessel the USV stands on for, while it is expected to keep out of the
way, is planned with its hull and the safety distance only (:data:`ROLE_HOLD`), so the plan
keeps course and speed; once the USV acts on a vessel crossing from port
(:data:`ROLE_STAND_ON_ACT`), that
vessel's domain reaches as far astern as a give-way vessel's reaches ahead, so the plan does
not turn to port to pass astern of it (Rule 17(c)); a vessel the USV overtakes has its domain
reach :data:`OVERTAKE_REACH` x ``t_sample`` further astern, so the plan draws out to pass it
before the close stage (Rules 8 and 13: early and readily apparent; with the symmetric domain
the first alteration came 0.5-1.5 km off, inside the 2.2 km close stage); and while the USV
gives way (head-on or
crossing) and has not altered course yet, a still *port guard* (:data:`ROLE_PORT_GUARD`)
lies along its course on the port side, so that its first alteration is to starboard (the
field prices a port turn as give-way more than a starboard one, SPEC §8). Each extension is a
second ellipse beside the symmetric domain (the union of the two is the planning domain), so
planning with the rules never lets the USV closer than the judged domain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ['HEAD_ON', 'GIVE_WAY', 'STAND_ON', 'OVERTAKING', 'OVERTAKEN', 'KINDS',
           'GIVE_WAY_KINDS', 'STAND_ON_KINDS', 'ROLE_HOLD', 'ROLE_STAND_ON_ACT', 'ROLE_PORT_GUARD',
           'ROLE_HEAD_ON_WIDE',
           'HEAD_ON_DEG', 'OVERTAKE_SECTOR_DEG', 'RANGE_SCALE', 'BOW_EXTENSION',
           'BOW_EXTENSION_SPEED', 'HEAD_ON_STARBOARD_FACTOR', 'HEAD_ON_STARBOARD_REACH_M',
           'OVERTAKE_REACH',
           'ColregParams', 'relative_bearing', 'classify', 'cpa', 'role_axes', 'wrap_pi']

HEAD_ON = 'head_on'
GIVE_WAY = 'crossing_give_way'
STAND_ON = 'crossing_stand_on'
OVERTAKING = 'overtaking'
OVERTAKEN = 'overtaken'
KINDS = (HEAD_ON, GIVE_WAY, STAND_ON, OVERTAKING, OVERTAKEN)
#: the observer keeps out of the way (Rules 13, 14, 15, 16)
GIVE_WAY_KINDS = (HEAD_ON, GIVE_WAY, OVERTAKING)
#: the observer keeps course and speed (Rule 17)
STAND_ON_KINDS = (STAND_ON, OVERTAKEN)
#: planner-only role: a stand-on encounter while the give-way vessel is expected to act
ROLE_HOLD = 'stand_on_hold'
#: planner-only role: a crossing stand-on encounter once the USV acts (Rule 17(a)(ii))
ROLE_STAND_ON_ACT = 'stand_on_act'
#: planner-only pseudo-vessel: a still area to port of the USV's course, kept while it gives
#: way and has not altered yet, so that its first alteration is not to port (its domain is
#: its hull: ``length`` along, ``beam`` across)
ROLE_PORT_GUARD = 'port_guard'
#: planning role of a head-on vessel whose domain reaches
#: :data:`HEAD_ON_STARBOARD_REACH_M` to starboard (the planner's, while no vessel crosses from
#: port: ``usv_planner.colregs.RoleKeeper.roles``)
ROLE_HEAD_ON_WIDE = 'head_on_wide'

#: [deg] half-width of the head-on window on each side of the bow (13-30 deg in the field)
HEAD_ON_DEG = 22.5
#: [deg] the overtaking sector: more than 22.5 deg abaft the beam (Rule 13(b))
OVERTAKE_SECTOR_DEG = (112.5, 247.5)
#: NTNU's evaluator ranges x this for our ship (module docstring)
RANGE_SCALE = 2.0
#: a give-way crossing vessel's planning domain reaches its speed (at most
#: :data:`BOW_EXTENSION_SPEED`) x this x the domain's ``t_sample`` further ahead (5 x 60 s =
#: 300 s of its run for the ship-scale domains, at most 1,050 m)
BOW_EXTENSION = 5.0
#: [m/s] the speed the bow extension is capped at: a fast crosser's 300 s reached 2.4 km,
#: and the USV waited that far off its track (fast_crosser_v2p5: +71 % travel time)
BOW_EXTENSION_SPEED = 3.5
#: a head-on vessel's planning domain grows on its starboard side by this x its side extent
HEAD_ON_STARBOARD_FACTOR = 1.0
#: [m] ... and at least this far from its track (beyond the judge's ``risk_cpa_m``: a pass
#: starboard to starboard inside it is a hard violation)
HEAD_ON_STARBOARD_REACH_M = 1100.0
#: [m per s of the domain's ``t_sample``] a vessel the USV overtakes has its planning domain
#: reach this x ``t_sample`` beyond its stern extent (1,680 m for the ship-scale domains,
#: 60 s): its blue zone (``blue_scale`` 1.5) then reaches about the close stage
#: (``stage2_m``, 2.2 km) astern of it, so the plan draws out to pass before it gets there
#: (Rules 8 and 13). At 18 (1,080 m) the first alteration came at the blue zone's edge,
#: 1.5 km off (docs/results.md, "Overtaking early")
OVERTAKE_REACH = 28.0


@dataclass(frozen=True)
class ColregParams:
    """Ranges [m], times [s], angles [deg] and speed fractions of the COLREG judging and of
    the planner's roles (module docstring: NTNU's settings x :data:`RANGE_SCALE`).

    ``stage1_m``: an encounter starts when the range falls below it (or at t = 0 inside it);
    ``stage2_m``: the close stage: the give-way vessel should have acted before it, the
    stand-on vessel may act from it on if the give-way vessel has not (Rule 17(a)(ii));
    ``stage3_m``: in extremis. ``risk_cpa_m``: a predicted (constant-velocity) or actual
    closest approach below it is a risk of collision. ``preferred_m`` / ``minimum_m`` /
    ``near_miss_m`` / ``collision_m``: passing distances (hull to hull) of the range score.
    ``apparent_deg`` / ``detectable_deg``: a course change readily apparent (Rule 8) /
    detectable; ``apparent_speed`` / ``detectable_speed``: the same as fractions of the
    speed. ``stand_on_port_deg``: a stand-on port alteration counted as a hard violation.
    ``act_tcpa_s``: the planner's stand-on acts once the time to CPA falls below it, too.
    ``react_s``: an encounter that begins inside the close stage may be acted on this long
    after it began without counting as late (three of the planner's 20 s replans).
    ``release_m``: the planner drops a role once past CPA and this far apart.
    """

    stage1_m: float = 2500.0 * RANGE_SCALE
    stage2_m: float = 1100.0 * RANGE_SCALE
    stage3_m: float = 200.0 * RANGE_SCALE
    risk_cpa_m: float = 1000.0
    preferred_m: float = 190.0 * RANGE_SCALE
    minimum_m: float = 100.0 * RANGE_SCALE
    near_miss_m: float = 50.0 * RANGE_SCALE
    collision_m: float = 30.0 * RANGE_SCALE
    apparent_deg: float = 30.0
    detectable_deg: float = 10.0
    apparent_speed: float = 0.5
    detectable_speed: float = 0.2
    stand_on_port_deg: float = 15.0
    act_tcpa_s: float = 300.0
    react_s: float = 60.0
    release_m: float = 800.0


def wrap_pi(a: float) -> float:
    """``a`` [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def relative_bearing(x: float, y: float, yaw: float, tx: float, ty: float) -> float:
    """Relative bearing [deg, clockwise from the bow, in [0, 360)] of the point (tx, ty) [m]
    from an observer at (x, y) [m] with yaw [rad, ENU]."""
    return math.degrees(-wrap_pi(math.atan2(ty - y, tx - x) - yaw)) % 360.0


def _in_sector(beta: float, lo: float, hi: float) -> bool:
    return lo <= beta <= hi


def classify(x: float, y: float, yaw: float, speed: float,
             tx: float, ty: float, tyaw: float, tspeed: float) -> str:
    """Encounter kind (one of :data:`KINDS`) from the view of the observer at (x, y) [m],
    yaw [rad], speed [m/s] towards the target at (tx, ty), tyaw, tspeed (module docstring)."""
    beta = relative_bearing(x, y, yaw, tx, ty)  # target seen from the observer
    beta_t = relative_bearing(tx, ty, tyaw, x, y)  # observer seen from the target
    lo, hi = OVERTAKE_SECTOR_DEG
    own_astern = _in_sector(beta_t, lo, hi)  # the observer is abaft the target's beam
    target_astern = _in_sector(beta, lo, hi)
    if own_astern and not target_astern:
        return OVERTAKING
    if target_astern and not own_astern:
        return OVERTAKEN
    if (beta <= HEAD_ON_DEG or beta >= 360.0 - HEAD_ON_DEG) and \
            (beta_t <= HEAD_ON_DEG or beta_t >= 360.0 - HEAD_ON_DEG):
        return HEAD_ON
    return GIVE_WAY if beta < 180.0 else STAND_ON


def cpa(x: float, y: float, vx: float, vy: float,
        tx: float, ty: float, tvx: float, tvy: float) -> tuple[float, float]:
    """(time to CPA [s], distance at CPA [m]) of two points at constant velocity; a time
    below 0 means the CPA is past (the distance is then the one now)."""
    rx, ry = tx - x, ty - y
    wx, wy = tvx - vx, tvy - vy
    w2 = wx * wx + wy * wy
    if w2 < 1e-12:
        return math.inf, math.hypot(rx, ry)
    t = -(rx * wx + ry * wy) / w2
    if t <= 0.0:
        return t, math.hypot(rx, ry)
    return t, math.hypot(rx + wx * t, ry + wy * t)


def role_axes(fore: float, stern: float, side: float, role: str, *, speed: float,
              length: float, beam: float, hull_sd: float, t_sample: float
              ) -> tuple[tuple[float, float, float], tuple[float, float, float, float] | None]:
    """The planning domain of a vessel in the encounter ``role`` (the USV's view: one of
    :data:`KINDS`, :data:`ROLE_HOLD`, :data:`ROLE_STAND_ON_ACT` or ``''`` for none), from its
    symmetric domain extents ``fore``, ``stern``, ``side`` [m] (margins included).

    Returns ``(axes, extension)``: ``axes`` the (fore, stern, side) of its own domain (the
    symmetric one, or the hull-only one of a held vessel), ``extension`` None or a second
    ellipse ``(fore, stern, side, starboard_shift)`` [m] that moves with the vessel, its
    centre ``starboard_shift`` to the vessel's starboard: the domain is the union of the two,
    so it always contains the symmetric one. The extensions scale with the domain's
    ``t_sample`` [s] (escape and least-risk plans shrink them with it); ``speed`` [m/s],
    ``length``, ``beam`` [m] of the vessel; ``hull_sd`` [m] what the domain adds to its hull
    (the USV's safety distance and the planner's margin), all a held vessel keeps."""
    axes = (fore, stern, side)
    run = abs(speed) * BOW_EXTENSION * t_sample
    if role == GIVE_WAY:  # from its centre to ``reach`` beyond its fore extent
        reach = min(abs(speed), BOW_EXTENSION_SPEED) * BOW_EXTENSION * t_sample
        return axes, (fore + reach, 0.0, side, 0.0)
    if role == ROLE_STAND_ON_ACT:  # from its centre to its whole run beyond its stern extent
        return axes, (0.0, stern + run, side, 0.0)
    if role == OVERTAKING:  # from its centre to OVERTAKE_REACH x t_sample beyond its stern
        return axes, (0.0, stern + OVERTAKE_REACH * t_sample, side, 0.0)
    if role in (HEAD_ON, ROLE_HEAD_ON_WIDE):  # widened to starboard, centred off that side
        extra = HEAD_ON_STARBOARD_FACTOR * side
        if role == ROLE_HEAD_ON_WIDE:
            extra = max(extra, HEAD_ON_STARBOARD_REACH_M - side)
        return axes, (fore, stern, side + 0.5 * extra, 0.5 * extra)
    if role == ROLE_PORT_GUARD:
        return (0.5 * length, 0.5 * length, 0.5 * beam), None
    if role == ROLE_HOLD:
        return (0.5 * length + hull_sd, 0.5 * length + hull_sd, 0.5 * beam + hull_sd), None
    return axes, None
