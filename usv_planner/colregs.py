"""The planner's COLREG roles (SPEC §8): each vessel's encounter decided once, kept stable
across replans until it is over, and handed to the optimizers as domain geometry only
(:func:`usv_interfaces_py.colregs.role_axes` through ``Vessel.role``).

ROS-free. :class:`RoleKeeper` is fed the USV's state and the tracks at every replan:

* a vessel's encounter is classified (:func:`usv_interfaces_py.colregs.classify`, the USV's
  view) when it comes within ``stage1_m`` (or at the first update inside it), as the judge
  classifies it (``usv_sim.colregs_judge``): a USV that has turned since for another vessel
  may see a crosser from port abaft its beam, and would otherwise plan it as overtaking it
  (three_ships_v2p5); it gets its role the first time it is within ``stage1_m`` with a
  risk of collision (constant-velocity CPA
  closer than ``risk_cpa_m``, ahead in time); the role then stays, whatever the geometry
  does, until the encounter is over: past CPA and ``release_m`` apart, or beyond
  ``stage1_m`` again; a vessel no longer tracked is forgotten; a vessel whose encounter is
  over gets no new role until it has been beyond ``stage1_m`` (one meeting, one role);
* a vessel within ``stage1_m`` without a risk on the USV's present course gets its role
  all the same when the plan the replan would fly runs into it (its constant-velocity track
  within ``risk_cpa_m`` of the plan's, :meth:`RoleKeeper.admit_intended`), and the replan is
  decided again with it (``FlightPlanner``): the rules apply to the manoeuvre that makes the
  risk, and the judge classifies from the start of the encounter; a stand-on encounter
  admitted so is acted on at once;
* an encounter that begins inside the close stage (``stage2_m``) keeps the symmetric domain:
  from there the rules' wider berths cost more room than there is (on random worlds vessels
  within 1.2 km at t = 0 ran the USV into red zones it missed without them); it gets the
  guards and the speed cap below all the same (they take the vessel no room);
* give-way roles (head-on, crossing give-way, overtaking) plan with their role's domain at
  once: the earlier the avoidance, the more apparent (Rule 8); a vessel it overtakes, its
  domain reaching far astern, keeps the symmetric domain while the USV stands on for another
  vessel (an early turn to pass it would bring the USV back past that one, Rule 17(c):
  imazu_17); head-on and crossing give-way also get a *port guard* (a still strip,
  :class:`PortGuard`) to port of the line along the course the USV had when the vessel came
  within ``stage1_m`` (the judge's reference, also when the role begins later), until it has
  altered course to starboard of that course by ``detectable_deg`` (a first alteration to
  port is a violation, SPEC §8). The strip is laid anew at every update, centred on the
  USV, its edge first laid 10 m clear of the grid node a plan from the USV starts at
  (:data:`GUARD_NODE_CLEARANCE_M`, the planner's grid known; else 55-75 m off the USV,
  :data:`GUARD_SLACK_CELLS`), following it to starboard at once and to port only as far as
  the USV moved: a gentle port turn cannot slip past its end, and a port turn does not end
  it (a strip laid once, ended by a turn to either side, let 12 of Imazu's give-way
  crossings turn to port first). A head-on or crossing give-way encounter that began outside
  the close stage plans with the strip's line :data:`GUARD_TURN_DEG` to starboard of that
  course while no vessel crosses from port (for a crossing, none within ``stage1_m``, with a
  role or not) and, for a crossing, while the USV overtakes none (:meth:`RoleKeeper._turned`):
  the plan makes a readily apparent alteration to starboard when the encounter begins,
  before the close stage (Rules 8 and 16: early and substantial; Rule 14(a): each alters to
  starboard, also when the other vessel already has: with compliant traffic the USV held its
  course and scored 0). Without it the give-way crossings of Imazu's cases turned at the
  last the domain allowed, 0.6-1.2 km off (rule score 0.1-0.5 where the turn came inside the
  close stage); where the turn leaves no plan, the strip along the course comes first
  (:meth:`Roles.looser`: the 800 m strait);
* while it gives way to a vessel crossing from starboard and also stands on for one crossing
  from port (no vessel head-on, none overtaken by it), the give-way port guard has a twin to
  starboard of the same line (a *lane*, :meth:`RoleKeeper._lane`): the plan keeps its course
  and gives way by speed (Rule 8(b)). A starboard turn for the vessel to starboard had to
  come back to port past the vessel on the port side before its CPA (Rule 17(c)), most of
  the judge's ``stand_on_port`` flags; the vessel from port keeps its symmetric domain there
  (the guards already forbid the port turn its reach astern prices); where the lane leaves
  no plan, the port guard alone comes first (:meth:`Roles.looser`, :attr:`Roles.plain`);
* while a crossing give-way encounter is in force, the plan flies no speed mode faster than
  the one the USV had when it began (at least the 2.5 m/s cruise, :meth:`RoleKeeper.max_mode`,
  :attr:`Roles.max_mode`: the optimizer's ``speed_prior`` gives the faster modes no ant).
  Without it the planner crossed ahead of Imazu's fine-angle crossers at 5 m/s, without a
  course change (13 of 29 give-way crossings), Rule 15's one named wrong;
* a stand-on role (crossing stand-on, overtaken) first *holds*: the vessel is planned with
  its hull and the safety distance only (:data:`usv_interfaces_py.colregs.ROLE_HOLD`), so
  the plan keeps course, and, while every encounter in force is held, its speed too: the
  plan flies the speed mode the USV had when the first held encounter began and no other,
  stops included (:attr:`Roles.speed_mode`, a per-plan setting: the optimizer's
  ``speed_prior`` gives the other modes no ant, :meth:`Roles.apply`; the stopped USV keeps
  no mode). Without it the suite's stand-on USV, started at 5 m/s, slowed to its 2.5 m/s
  cruise while it should keep speed (Rule 17(a)(i); a speed change of half is a manoeuvre
  the judge's ``P_hold`` counts in full). A replan that finds no plan at the held speed
  plans without it (``FlightPlanner``). It *acts* (the full domain; for a
  crossing from port with its stern reach extended, so the plan does not turn to port to
  pass astern of it, Rule 17(c)) once the range is within ``stage2_m`` or the time to CPA
  below ``act_tcpa_s`` while the vessel is seen not to keep out of the way: its predicted
  CPA still inside the reach of its domain. Acting, once begun, stays until the end. While
  the USV gives way to another vessel it acts on its stand-on encounters too: it is
  manoeuvring anyway, and must not turn to port behind a vessel on its port side;
* while it acts on a crossing from port (or keeps clear of it while giving way, or it began
  close), before CPA and with the vessel on its port side, a *side guard*
  (:meth:`RoleKeeper.side_guards`, a strip like the port guard) lies to port of the line
  :data:`SIDE_GUARD_ALLOW_DEG` to port of the course the USV had when the close stage began
  (when it came within ``stage2_m``, stricter than the judge's reference, the course at
  the start; or when the encounter began),
  centred on the USV and reaching its run to the predicted CPA ahead: a plan heading more
  than that to port runs into it (the judge's ``stand_on_port``, Rule 17(c));
* a replan that finds no plan with the roles, or only an escape or least-risk one, plans with
  them once more at four times the iterations (``usv_planner.flight.RETRY_EFFORT``), then
  gives way by stopping (Rule 8(e): the USV brakes, waits 60, 120 or 240 s where it comes to
  rest and goes on with the roles, ``FlightPlanner._wait``; on random world 5 the relaxed
  roles turned to port ahead of a crosser 1.2 km off), then with the guards alone
  (:meth:`Roles.guards_only`: the symmetric domains), then, if that finds no plan either,
  without any role (:meth:`Roles.relaxed`, ``FlightPlanner``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from usv_interfaces_py.colregs import (GIVE_WAY, HEAD_ON, OVERTAKEN, OVERTAKING,
                                       ROLE_HEAD_ON_WIDE, ROLE_HOLD,
                                       ROLE_PORT_GUARD, ROLE_STAND_ON_ACT, STAND_ON,
                                       STAND_ON_KINDS, ColregParams, classify, cpa,
                                       relative_bearing, wrap_pi)
from usv_interfaces_py.domain import domain_axes
from usv_interfaces_py.grid import Grid
from usv_interfaces_py.grid import nearest_mode as _nearest_mode
from usv_interfaces_py.scenario import SPEED_MODES, Vessel
from usv_interfaces_py.tracks import Track

__all__ = ['RoleKeeper', 'Roles', 'Encounter', 'PortGuard', 'GUARD_SLACK_CELLS',
           'GUARD_WIDTH_CELLS', 'SIDE_GUARD_ALLOW_DEG', 'CRUISE_MODE', 'hold_prior',
           'cap_prior', 'nearest_mode']

#: a guard's width [grid cells]
GUARD_WIDTH_CELLS = 4.0
#: [m] the port guard reaches at least this far ahead of the USV (and as far astern), and
#: twice its run to the predicted CPA
GUARD_MIN_LENGTH_M = 1000.0
#: a guard's edge lies between these many grid cells to port of the USV: never nearer than
#: the grid node the plan may start from, and it follows the USV to starboard at once but to
#: port only by what the USV itself moved (the plan gains no room to port)
GUARD_SLACK_CELLS = (0.55, 0.75)
#: [m] with the planner's grid known, a guard's edge lies this far to port of the grid node a
#: plan from the USV starts at (or of the USV, if that is further to port), and is first laid
#: there: 55 m off the USV, a first grid leg up to 24 deg to port of the USV's heading
#: passed inside it (the planner's 16 directions are 18-27 deg apart, the judge counts 10)
GUARD_NODE_CLEARANCE_M = 10.0
#: [m] a side guard reaches at least this far ahead of the USV (and to its predicted CPA)
SIDE_GUARD_MIN_AHEAD_M = 500.0
#: [deg] a side guard's edge runs this much to port of the USV's course at the start: a plan
#: may come back towards its route at up to this angle, under the judge's 15 deg
#: (``ColregParams.stand_on_port_deg``); parallel to the course, the strip held the USV off
#: its route until the vessel had passed
SIDE_GUARD_ALLOW_DEG = 10.0
#: [deg] a head-on or crossing give-way encounter's port guard lies along a line this far to
#: starboard of the USV's course (:meth:`RoleKeeper._turned`)
GUARD_TURN_DEG = 25.0
#: [s] the intended track is checked for a risk of collision at this spacing
#: (:meth:`RoleKeeper.admit_intended`)
INTENDED_STEP_S = 5.0


def nearest_mode(speed: float) -> int:
    """Index of the speed mode (:data:`usv_interfaces_py.scenario.SPEED_MODES`) nearest
    ``speed`` [m/s] (:func:`usv_interfaces_py.grid.nearest_mode`)."""
    return _nearest_mode(SPEED_MODES, float(speed))


def hold_prior(mode: int) -> tuple[float, ...]:
    """The optimizer's ``speed_prior`` of a plan that keeps speed mode ``mode``: 1 for it, 0
    for every other mode and for the stop (the kernels give a zero-prior mode no ant)."""
    return tuple(1.0 if i == mode else 0.0 for i in range(len(SPEED_MODES)))


def cap_prior(prior, mode: int) -> tuple[float, ...]:
    """``prior`` (an optimizer's ``speed_prior``) with every speed mode faster than ``mode``
    given no ant: the plan of a give-way vessel that may not speed up."""
    return tuple(float(p) if i <= mode else 0.0 for i, p in enumerate(prior))


#: the speed mode a give-way crossing may always fly, whatever it began at: the cruise
#: (2.5 m/s; a USV slowed for another vessel may resume it)
CRUISE_MODE = 1


@dataclass(frozen=True)
class Roles:
    """What one replan plans with: ``by_id`` the planning role of each vessel id, ``extra``
    the planner's pseudo-vessels (port guards), ``speed_mode`` the speed mode the plan keeps
    (stand-on hold; None: any), ``max_mode`` the fastest speed mode it may fly (give-way:
    no speeding up to cross ahead; None: any)."""

    by_id: dict
    extra: tuple = ()
    speed_mode: int | None = None
    #: stand-on side guards (pseudo-vessels like ``extra``; dropped by :meth:`relaxed`)
    side: tuple = ()
    max_mode: int | None = None
    #: the port guards laid along the USV's course without a lane's starboard strips
    #: (``extra`` has a give-way encounter's turned to starboard,
    #: :data:`GUARD_TURN_DEG`, or the lane, :meth:`RoleKeeper._lane`); () when they
    #: are ``extra``
    plain: tuple = ()

    def describe(self) -> str:
        """``1:head_on 3:stand_on_hold +1 port guard`` for /diagnostics (``+1 lane guard``:
        a lane's starboard strip, :meth:`RoleKeeper._lane`)."""
        text = ' '.join(f'{vid}:{role}' for vid, role in sorted(self.by_id.items()))
        lane = len(self.extra) - len(self.plain) if self.plain else 0  # starboard twins
        ports = len(self.extra) - lane
        if ports:
            text += f' +{ports} port guard' + ('s' if ports > 1 else '')
        if lane:
            text += f' +{lane} lane guard' + ('s' if lane > 1 else '')
        if self.side:
            text += f' +{len(self.side)} side guard' + ('s' if len(self.side) > 1 else '')
        if self.speed_mode is not None:
            text += f' keeps {SPEED_MODES[self.speed_mode]:g} m/s'
        if self.max_mode is not None:
            text += f' at most {SPEED_MODES[self.max_mode]:g} m/s'
        return text

    def relaxed(self) -> Roles:
        """No COLREG roles at all: the paper's symmetric domains, without the guards, the
        stand-on's speed hold and the give-way's speed cap (a replan that finds no plan with
        the roles, or only an escape or least-risk one, plans with these: on the random
        worlds keeping the roles' domains there left two collisions, dropping them none)."""
        return replace(self, by_id={}, extra=(), speed_mode=None, side=(), max_mode=None,
                       plain=())

    def guards_only(self) -> Roles:
        """The guards alone: the symmetric domains, no speed hold and no speed cap, but the
        port and side guards kept (they take the vessels no room, only the turn to port). A
        replan that finds no plan with the full roles tries these before :meth:`relaxed`, so
        that an escape from a role's domain need not also drop the rule against turning to
        port (on the random worlds it rarely helps: in their crowded starts the guards
        themselves are what leaves no plan, docs/results.md)."""
        return replace(self, by_id={}, speed_mode=None, max_mode=None,
                       extra=self.plain or self.extra, plain=())

    def looser(self) -> tuple[Roles, ...]:
        """What a replan that finds no plan with these roles tries next, in order:
        the port guards along the course (when a head-on's is turned or a lane is laid),
        :meth:`guards_only` (when it plans anything else) and :meth:`relaxed`."""
        if not self.strict:
            return ()
        tiers = []
        if self.plain:  # the head-on's apparent alteration, the lane: the rest may fit
            tiers.append(replace(self, extra=self.plain, plain=()))
        guards = self.guards_only()
        if (self.extra or self.side) and guards != self:
            tiers.append(guards)
        return (*tiers, self.relaxed())

    @property
    def strict(self) -> bool:
        """Whether :meth:`relaxed` would plan anything else."""
        return self.speed_mode is not None or bool(self.side) or self.max_mode is not None \
            or bool(self.extra)

    def apply(self, scenario):
        """``scenario`` (a ``Scenario``) as these roles plan it: each vessel with its role,
        the pseudo-vessels added, and with a speed hold the optimizer's ``speed_prior``
        :func:`hold_prior` (ACO and ACOLS; PSO's legs pick their own modes)."""
        if self.by_id or self.extra or self.side:
            scenario = replace(scenario, vessels=tuple(
                replace(v, role=self.by_id.get(v.id, '')) for v in scenario.vessels)
                + tuple(self.extra) + tuple(self.side))
        if self.speed_mode is not None:
            scenario = replace(scenario, optimizer=replace(
                scenario.optimizer, speed_prior=hold_prior(self.speed_mode)))
        elif self.max_mode is not None:
            scenario = replace(scenario, optimizer=replace(
                scenario.optimizer,
                speed_prior=cap_prior(scenario.optimizer.speed_prior, self.max_mode)))
        return scenario


@dataclass(frozen=True)
class PortGuard:
    """A still strip (a port or side guard, module docstring): from (x, y) [m] along
    ``course`` [rad] for ``length`` [m], its starboard edge ``offset`` [m] to port of that
    line, ``width`` [m] wide."""

    x: float
    y: float
    course: float
    length: float
    offset: float
    width: float

    def vessel(self, vid: int) -> Vessel:
        """As the pseudo-vessel the planner plans around (id ``vid`` < 0, still)."""
        c, s = math.cos(self.course), math.sin(self.course)
        lat = self.offset + 0.5 * self.width  # to port: (-s, c)
        cx = self.x + 0.5 * self.length * c - lat * s
        cy = self.y + 0.5 * self.length * s + lat * c
        return Vessel(id=vid, x=cx, y=cy, heading=self.course, speed=0.0, length=self.length,
                      beam=self.width, role=ROLE_PORT_GUARD)


@dataclass
class Encounter:
    """One vessel's encounter as the planner keeps it: ``kind`` (the USV's view), since
    ``start_s`` [s], and whether the USV acts on it (stand-on kinds)."""

    kind: str
    start_s: float
    acting: bool = False
    guard: PortGuard | None = None
    #: the port guard laid along the USV's course (``guard`` itself unless it is turned)
    plain_guard: PortGuard | None = None
    #: [m] the turned guard's starboard edge to port of its line (``guard_edge``'s twin)
    turned_edge: float = math.inf
    #: a crossing give-way's strip to starboard of the port guard's line (the lane's other
    #: side, :meth:`RoleKeeper._lane`), and its edge (to starboard of the line)
    stbd_guard: PortGuard | None = None
    stbd_edge: float = math.inf
    #: (x [m], y [m]) of the USV when it became the give-way vessel and its course when the
    #: vessel came within stage1_m (the judge's reference): the port guard's line, kept
    #: until it alters course to starboard of that course
    guard_from: tuple[float, float, float] | None = None
    #: [m] the port guard's starboard edge to port of that line
    guard_edge: float = math.inf
    #: it began inside the close stage (stage2_m): planned with the symmetric domain
    close: bool = False
    #: the USV's speed mode when it began (:func:`nearest_mode`; a stand-on holds it)
    speed_mode: int = 0
    #: [rad] the USV's course when the vessel came within stage1_m, and for a crossing
    #: stand-on when it came within stage2_m (the rules' reference: the judge's)
    course: float = 0.0
    #: a crossing stand-on that began outside the close stage has come within stage2_m
    in_close_stage: bool = False
    #: a crossing stand-on's guard against port turns, renewed at every update
    side_guard: PortGuard | None = None
    #: [m] where the USV was then
    origin: tuple[float, float] = (0.0, 0.0)
    #: [m] the side guard's starboard edge to port of the line along ``course`` through
    #: ``origin`` (it moves to port no more than the USV does, :data:`GUARD_SLACK_CELLS`)
    side_edge: float = math.inf


class RoleKeeper:
    """The planner's encounter roles, stable across replans (module docstring)."""

    def __init__(self, domain, *, params: ColregParams = ColregParams(),
                 margin_m: float = 0.0, grid_resolution: float = 100.0,
                 grid: Grid | None = None) -> None:
        self.domain = domain
        self.params = params
        self.margin_m = float(margin_m)
        #: the planner's grid: a guard is laid just clear of the node a plan starts from
        #: (:data:`GUARD_NODE_CLEARANCE_M`); without it, :data:`GUARD_SLACK_CELLS` off the USV
        self.grid = grid
        self.grid_resolution = float(grid.resolution if grid is not None else grid_resolution)
        self.encounters: dict[int, Encounter] = {}
        #: vessels whose encounter is over, until they are beyond stage1_m (no second role
        #: for one meeting: a USV manoeuvring past a vessel can see the CPA pass and return)
        self.done: set[int] = set()
        #: ``{vessel id: (kind, USV course [rad])}`` when it came within stage1_m, kept while
        #: it stays within: an encounter is classified when it starts, as the judge does
        #: (usv_sim.colregs_judge), not when the risk shows
        self.entry: dict[int, tuple[str, float]] = {}

    def update(self, now_s: float, state, tracks, tracks_stamp_s: float | None = None
               ) -> dict[int, str]:
        """Roles for this replan: ``{vessel id: planning role}`` from the USV ``state``
        ``[x, y, yaw, u, v, ...]`` (body velocity) and ``tracks`` ``(n, 7)`` ``[x, y, vx,
        vy, length, beam, id]`` stamped ``tracks_stamp_s`` (default ``now_s``). Rows with
        non-finite values are left out (the replanner drops them too)."""
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        if tracks is None or st.size < 3 or not np.all(np.isfinite(st[:3])):
            return self.roles()
        arr = np.asarray(tracks, dtype=np.float64)
        if arr.size == 0:
            self.encounters.clear()
            self.entry.clear()
            return {}
        arr = arr.reshape(-1, len(Track))
        x, y, yaw = float(st[0]), float(st[1]), float(st[2])
        u = float(st[3]) if st.size >= 5 and math.isfinite(st[3]) else 0.0
        v = float(st[4]) if st.size >= 5 and math.isfinite(st[4]) else 0.0
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = u * c - v * s, u * s + v * c
        dt = 0.0 if tracks_stamp_s is None else float(now_s) - float(tracks_stamp_s)
        p = self.params
        seen = set()
        for tx, ty, tvx, tvy, length, beam, vid in arr:
            if not np.all(np.isfinite((tx, ty, tvx, tvy, length, beam, vid))):
                continue
            vid = int(vid)
            seen.add(vid)
            tx, ty = tx + tvx * dt, ty + tvy * dt
            rng = math.hypot(tx - x, ty - y)
            tcpa, dcpa = cpa(x, y, vx, vy, tx, ty, tvx, tvy)
            if rng > p.stage1_m:
                self.entry.pop(vid, None)
            elif vid not in self.entry:
                self.entry[vid] = (classify(x, y, yaw, math.hypot(vx, vy), tx, ty,
                                            math.atan2(tvy, tvx), math.hypot(tvx, tvy)), yaw,
                                   (x, y))
            enc = self.encounters.get(vid)
            if enc is not None:
                over = (tcpa <= 0.0 and rng > p.release_m) or rng > p.stage1_m
                if over:
                    del self.encounters[vid]
                    self.done.add(vid)
                    continue
            if vid in self.done:
                if rng > p.stage1_m:
                    self.done.discard(vid)
                continue
            if enc is None:
                if rng <= p.stage1_m and 0.0 < tcpa < math.inf and dcpa < p.risk_cpa_m:
                    enc = self._begin(vid, now_s, rng, math.hypot(vx, vy), x, y, yaw)
                else:
                    continue
            if enc.guard_from is not None:
                gx, gy, gc = enc.guard_from
                if math.degrees(wrap_pi(yaw - gc)) <= -p.detectable_deg:
                    enc.guard_from, enc.guard, enc.plain_guard = None, None, None  # starboard
                    enc.stbd_guard = None
                else:
                    ahead = math.hypot(vx, vy) * tcpa if 0.0 < tcpa < math.inf else 0.0
                    self._lay_port_guard(enc, x, y, max(GUARD_MIN_LENGTH_M, 2.0 * ahead))
            if enc.kind in STAND_ON_KINDS and not enc.acting:
                speed = math.hypot(tvx, tvy)
                fore, stern, side = domain_axes(speed, length, beam, self.domain,
                                                margin_m=self.margin_m)
                reach = max(fore, stern, side)
                close = rng <= p.stage2_m or (0.0 < tcpa < p.act_tcpa_s)
                enc.acting = close and 0.0 < tcpa and dcpa < reach
            if enc.kind == STAND_ON and not enc.close and not enc.in_close_stage \
                    and rng <= p.stage2_m:
                # the close stage begins: the side guard is laid from the course the USV
                # has now (it may have turned since for another vessel). The judge counts
                # port turns from the course at the start, which allows more; laid from
                # that course, the guard let the plan head 10 deg to port of it and the
                # autopilot's overshoot cross the judge's 15 deg (suite seeds 0-15: 18/320
                # violated against 10/319)
                enc.in_close_stage = True
                enc.course, enc.origin, enc.side_edge = yaw, (x, y), math.inf
            enc.side_guard = None
            if enc.kind == STAND_ON and 0.0 < tcpa < math.inf \
                    and relative_bearing(x, y, yaw, tx, ty) > 180.0:
                enc.side_guard = self._side_guard(enc, x, y, math.hypot(vx, vy) * tcpa)
        for vid in list(self.encounters):
            if vid not in seen:
                del self.encounters[vid]
        self.done &= seen
        for vid in list(self.entry):
            if vid not in seen:
                del self.entry[vid]
        return self.roles()

    def admit_intended(self, now_s: float, state, tracks, path,
                       tracks_stamp_s: float | None = None) -> list[int]:
        """Give a role to each vessel the USV's *intended* track would bring into a risk of
        collision: a vessel within ``stage1_m`` (classified, :attr:`entry`) with no encounter
        in force, whose constant-velocity track comes within ``risk_cpa_m`` of ``path`` (the
        plan's rows ``(t [s], x, y [m], ...)``, sampled every :data:`INTENDED_STEP_S`) while
        it stays within ``stage1_m`` of it. :meth:`update` sees only the risk on the USV's
        present course; the rules, and the judge, apply from the start of the encounter to
        the manoeuvre that makes the risk: on random worlds the USV started on a heading of
        its own, turned to port towards its route and so crossed give-way vessels' bows, its
        first alteration to port (28 of 67 flags). A stand-on encounter admitted so is acted
        on at once (the USV is not keeping its course: it is turning to its route), with
        the side guard against the turn to port. Returns the admitted ids (sorted)."""
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        rows = np.asarray(path, dtype=np.float64)
        if tracks is None or not self.entry or rows.ndim != 2 or len(rows) < 2 \
                or st.size < 3 or not np.all(np.isfinite(st[:3])):
            return []
        arr = np.asarray(tracks, dtype=np.float64)
        if arr.size == 0:
            return []
        arr = arr.reshape(-1, len(Track))
        p = self.params
        t0 = float(now_s)
        ts = np.arange(max(t0, float(rows[0, 0])), float(rows[-1, 0]), INTENDED_STEP_S)
        if ts.size == 0:
            return []
        px = np.interp(ts, rows[:, 0], rows[:, 1])
        py = np.interp(ts, rows[:, 0], rows[:, 2])
        stamp = t0 if tracks_stamp_s is None else float(tracks_stamp_s)
        x, y, yaw = float(st[0]), float(st[1]), float(st[2])
        u = float(st[3]) if st.size >= 4 and math.isfinite(st[3]) else 0.0
        admitted = []
        for tx, ty, tvx, tvy, _length, _beam, vid in arr:
            if not np.all(np.isfinite((tx, ty, tvx, tvy, vid))):
                continue
            vid = int(vid)
            if vid not in self.entry or vid in self.encounters or vid in self.done:
                continue
            d = np.hypot(tx + tvx * (ts - stamp) - px, ty + tvy * (ts - stamp) - py)
            beyond = np.flatnonzero(d > p.stage1_m)
            meeting = d[:beyond[0]] if beyond.size else d  # this encounter, not a later one
            if meeting.size == 0 or float(np.min(meeting)) >= p.risk_cpa_m:
                continue
            rng = math.hypot(tx + tvx * (t0 - stamp) - x, ty + tvy * (t0 - stamp) - y)
            enc = self._begin(vid, t0, rng, abs(u), x, y, yaw, acting=True)
            kind = enc.kind
            if enc.guard_from is not None:
                self._lay_port_guard(enc, x, y, GUARD_MIN_LENGTH_M)
            if kind == STAND_ON and relative_bearing(x, y, yaw, tx, ty) > 180.0:
                enc.side_guard = self._side_guard(enc, x, y, SIDE_GUARD_MIN_AHEAD_M)
            admitted.append(vid)
        return sorted(admitted)

    def _begin(self, vid: int, now_s: float, rng: float, speed: float, x: float, y: float,
               yaw: float, acting: bool = False) -> Encounter:
        """Put vessel ``vid``'s encounter in force at ``now_s`` [s], classified as it was
        when it came within ``stage1_m`` (:attr:`entry`), ``rng`` [m] off, the USV at (x, y)
        [m] on ``yaw`` [rad] at ``speed`` [m/s]; a give-way kind gets its port guard's line
        (close or not: a strip takes no room), a stand-on kind ``acting`` at once if asked."""
        kind, course, origin = self.entry[vid]
        enc = self.encounters[vid] = Encounter(
            kind, float(now_s), close=rng <= self.params.stage2_m,
            speed_mode=nearest_mode(speed), course=course, origin=origin,
            acting=acting and kind in STAND_ON_KINDS)
        if kind in (HEAD_ON, GIVE_WAY):
            # the line along the course the USV had when the vessel came within stage1_m,
            # the judge's reference for the first alteration: a role that begins later (the
            # risk showing only after a turn) still forbids what the judge counts as a port
            # turn (imazu_14: back to port after an early starboard turn for another vessel)
            enc.guard_from = (x, y, course)
        return enc

    def _lay_port_guard(self, enc: Encounter, x: float, y: float, reach: float) -> None:
        """Lay ``enc``'s port guard beside the USV at (x, y), ``reach`` [m] ahead and astern:
        ``plain_guard`` along the course and, for an encounter that began outside the close
        stage, ``guard`` turned :data:`GUARD_TURN_DEG` to starboard (each line with its own
        edge; :meth:`guards` picks which, :meth:`_turned`)."""
        gx, gy, gc = enc.guard_from
        enc.plain_guard, enc.guard_edge = self._strip(gc, (gx, gy), enc.guard_edge, x, y,
                                                      reach)
        enc.guard = enc.plain_guard
        if enc.kind == GIVE_WAY:  # the same line walked the other way: its starboard side
            enc.stbd_guard, enc.stbd_edge = self._strip(gc + math.pi, (gx, gy), enc.stbd_edge,
                                                        x, y, reach)
        if not enc.close:
            enc.guard, enc.turned_edge = self._strip(
                gc - math.radians(GUARD_TURN_DEG), (gx, gy), enc.turned_edge, x, y, reach)

    def _lane(self) -> bool:
        """Whether a crossing give-way encounter plans in a *lane*, its port guard and a
        strip to starboard of the same line: while the USV also stands on for a vessel
        crossing from port (and meets no vessel head-on and overtakes none), its give-way
        action is a change of speed, not of course (Rule 8(b): course or speed; Rule 16,
        Rule 17(a)): a starboard turn for the vessel to starboard must later come back to
        port past the vessel on the port side, Rule 17(c)'s wrong (Imazu 11, 19 and 21: 16
        of Imazu's 17 stand-on flags, seeds 0-7). In a lane the vessel from port keeps its
        symmetric domain (:meth:`roles`)."""
        kinds = {e.kind for e in self.encounters.values()}
        return GIVE_WAY in kinds and STAND_ON in kinds and HEAD_ON not in kinds \
            and OVERTAKING not in kinds

    def _turned(self, enc: Encounter) -> bool:
        """Whether ``enc`` plans with its port guard turned to starboard (Rules 8, 14(a)
        and 16: an apparent alteration, early; each alters to starboard head-on, also when
        the other already has): a head-on or crossing give-way encounter that began outside
        the close stage, while no crossing from port is in force (the USV would have to come
        back past that vessel, on its port side, Rule 17(c)) and, for a crossing, while no
        vessel within ``stage1_m`` crosses from port (three_ships_v2p5: its role begins
        later, after the turn) and the USV overtakes none (on Imazu 15 and 20 the early turn
        brought it up behind the vessel it overtook: held there to the time limit once, and
        a vessel from starboard seen on its port side, stood on for and turned from to
        port)."""
        if enc.guard is enc.plain_guard:  # laid along the course: it began close
            return False
        kinds = {e.kind for e in self.encounters.values()}
        if enc.kind == HEAD_ON:
            return STAND_ON not in kinds
        return not self._from_port_near() and OVERTAKING not in kinds

    def _from_port_near(self) -> bool:
        """Whether a vessel within ``stage1_m`` crosses from port, with a role or not yet
        (classified when it came within range)."""
        return STAND_ON in ({e.kind for e in self.encounters.values()}
                            | {kind for kind, _course, _origin in self.entry.values()})

    def _side_guard(self, enc: Encounter, x: float, y: float, ahead: float) -> PortGuard:
        """The strip to port of the line :data:`SIDE_GUARD_ALLOW_DEG` to port of the
        encounter's reference course (``enc.course``, through ``enc.origin``), beside the USV
        at (x, y) and reaching ``ahead`` [m] (its run to the predicted CPA, at least
        :data:`SIDE_GUARD_MIN_AHEAD_M`) ahead and as far astern: a plan that heads further
        to port than that runs into it (the judge's ``stand_on_port``)."""
        guard, enc.side_edge = self._strip(
            enc.course + math.radians(SIDE_GUARD_ALLOW_DEG), enc.origin, enc.side_edge, x, y,
            max(SIDE_GUARD_MIN_AHEAD_M, ahead))
        return guard

    def _strip(self, course: float, origin: tuple[float, float], edge: float, x: float,
               y: float, reach: float) -> tuple[PortGuard, float]:
        """A still strip to port of the line along ``course`` [rad] through ``origin``,
        centred on the USV at (x, y) and reaching ``reach`` [m] ahead and astern of it; its
        starboard edge ``edge`` [m] to port of the line moves to port only as far as the USV
        does (:data:`GUARD_SLACK_CELLS`). Returns the strip and its new edge."""
        res = self.grid_resolution
        c, s = math.cos(course), math.sin(course)
        lat = -(x - origin[0]) * s + (y - origin[1]) * c
        lo, hi = (q * res for q in GUARD_SLACK_CELLS)
        if self.grid is not None:  # just clear of the node a plan from here starts at
            nx, ny = self.grid.snap(x, y)
            node = -(nx - origin[0]) * s + (ny - origin[1]) * c
            lo = max(node - lat, 0.0) + GUARD_NODE_CLEARANCE_M
            hi = max(hi, lo)
            if not math.isfinite(edge):  # first laid: no room to port at all
                edge = lat + lo
        edge = lat + min(max(edge - lat, lo), hi)
        return PortGuard(x - reach * c, y - reach * s, course, 2.0 * reach, edge - lat,
                         GUARD_WIDTH_CELLS * res), edge

    def planning_roles(self) -> Roles:
        """The :class:`Roles` of the last :meth:`update`: roles, port guards, and the speed
        mode to keep (:meth:`speed_mode`)."""
        guards, plain = self.guards(), self.guards(plain=True)
        return Roles(self.roles(), tuple(guards), self.speed_mode(),
                     tuple(self.side_guards(first_id=-1 - len(guards))),
                     self.max_mode(), plain=() if plain == guards else tuple(plain))

    def max_mode(self) -> int | None:
        """The fastest speed mode a plan may fly: while a crossing give-way encounter is in
        force (one that began close too), the mode the USV had when the first of them began,
        and at least :data:`CRUISE_MODE`; None when there is none. A give-way vessel that
        speeds up crosses ahead of the other's bow, the one thing Rule 15 names: on Imazu's
        encounters the planner crossed ahead of fine-angle crossers at 5 m/s, 1.0-1.8 km
        clear, without a course change."""
        giving = [e for e in self.encounters.values() if e.kind == GIVE_WAY]
        if not giving:
            return None
        return max(min(giving, key=lambda e: e.start_s).speed_mode, CRUISE_MODE)

    def speed_mode(self) -> int | None:
        """The speed mode a plan keeps: while every encounter in force is a held stand-on
        one (none acts, none gives way, none began close), the mode the USV had when the
        first of them began; None when there is no such encounter or it began stopped."""
        roles = self.roles()
        held = [e for vid, e in self.encounters.items() if roles.get(vid) == ROLE_HOLD]
        if not held or len(held) != len(self.encounters):
            return None
        mode = min(held, key=lambda e: e.start_s).speed_mode
        return mode if mode > 0 else None

    def guards(self, plain: bool = False) -> list[Vessel]:
        """The port guards in force, as pseudo-vessels (ids -1, -2, ...) for the planning
        scenario, and with a lane (:meth:`_lane`) their starboard twins; ``plain``: each
        laid along the USV's course (a head-on's not turned), no lane."""
        out = []
        for vid in sorted(self.encounters):
            enc = self.encounters[vid]
            g = enc.guard if not plain and self._turned(enc) else enc.plain_guard
            if g is not None:
                out.append(g.vessel(-1 - len(out)))
        if not plain and self._lane():
            for vid in sorted(self.encounters):
                g = self.encounters[vid].stbd_guard
                if g is not None:
                    out.append(g.vessel(-1 - len(out)))
        return out

    def side_guards(self, first_id: int = -1) -> list[Vessel]:
        """The stand-on side guards in force (crossing stand-on encounters the USV acts on,
        or keeps clear of while giving way to another, before CPA and with the vessel on its
        port side, Rule 17(c)), as pseudo-vessels with ids ``first_id``, ``first_id - 1``, ..."""
        out = []
        busy = self._busy()
        for vid in sorted(self.encounters):
            enc = self.encounters[vid]
            if enc.side_guard is not None and (enc.acting or busy or enc.close):
                out.append(enc.side_guard.vessel(first_id - len(out)))
        return out

    def _stands_on(self) -> bool:
        """Whether an encounter of a stand-on kind (crossing from port, being overtaken) is
        in force: the USV owes that vessel its course and speed (Rule 17)."""
        return any(e.kind in STAND_ON_KINDS for e in self.encounters.values())

    def _busy(self) -> bool:
        """Whether the USV gives way to a vessel (head-on, crossing or overtaking): then it
        cannot keep course and speed for another, and keeps clear of that one too (it acts
        on it), never behind it by a port turn."""
        return any(e.kind not in STAND_ON_KINDS for e in self.encounters.values())

    def roles(self) -> dict[int, str]:
        """``{vessel id: planning role}`` of the encounters in force."""
        out = {}
        busy = self._busy()
        lane = self._lane()
        standing = self._stands_on()
        from_port = self._from_port_near()
        for vid, enc in self.encounters.items():
            if enc.close:  # no room for the rules' geometry: avoid it as the paper does
                continue
            if enc.kind in STAND_ON_KINDS:
                if not (enc.acting or busy):
                    out[vid] = ROLE_HOLD
                elif enc.kind == STAND_ON and lane:
                    # in a lane the guards forbid the port turn the reach astern is there
                    # to price: the symmetric domain (imazu_16: with the reach astern of two
                    # vessels from port the lane left no plan, 13 flags of 16; without, 2)
                    continue
                else:
                    out[vid] = ROLE_STAND_ON_ACT if enc.kind == STAND_ON else OVERTAKEN
            elif enc.kind == HEAD_ON:
                # its domain reaches 1.1 km to starboard while no vessel within stage 1
                # crosses from port: passing starboard to starboard inside the judge's risk
                # range is a hard violation; with a crosser from port the wider push to
                # starboard brought the USV back to port past it (three_ships_v2p5: 3 -> 6
                # stand_on_port over seeds 0-15)
                out[vid] = HEAD_ON if from_port else ROLE_HEAD_ON_WIDE
            elif enc.kind == OVERTAKING and standing:
                # no early turn to pass it that would bring the USV back past the vessel it
                # stands on for (imazu_17: 3 stand_on_port flags in 4 seeds with the reach)
                continue
            else:
                out[vid] = enc.kind
        return out
