"""Plans the ship can fly, kept steady between replans (SPEC §7): the closed-loop layer.

ROS-free. :class:`FlightPlanner` wraps a :class:`~usv_planner.replanner.Replanner` (which
plans on the grid with the planner's margins) and adds what flying a plan needs:

* **Commitment.** A replan starts from where the USV will be ``commit_horizon_s`` ahead on
  the plan in force: the first grid row of that plan stamped at or after ``now +
  commit_horizon_s``, a grid node with a grid heading and a speed mode, so the optimizer
  starts exactly there. The published plan keeps the committed part (the plan in force up to
  that row) and appends the new one. The USV is off its plan (farther than ``deviation_m``
  from where the plan says it is now), there is no plan yet, the goal changed, or the latest
  tracks put a red zone on the committed part (a vessel turned): then it plans from the
  USV's own state, as the Replanner alone does.
* **Hysteresis.** The new plan replaces the plan in force only when the plan in force has
  become infeasible on the latest inputs (the optimizer's own check: islands + margins, red
  zones of the predicted vessels) or the new one's objective is lower by ``replace_margin``
  of it; otherwise the plan in force stays (``kept``). A plan in force made under other
  COLREG roles (an encounter began or ended since) is replaced by any better one.
* **Flyable output.** The grid plan is turned into a curvature-bounded path of fillets of
  ``turn_radius_m`` (:func:`usv_planner.smoothing.flyable_path`), re-stamped from its
  speeds and clearance-checked against the planning margins (islands and the predicted
  vessels' red zones); where a fillet would break clearance the grid corner stays. The path
  ends at the goal itself (the optimizer's ends at a grid point of the goal region) on a
  **straight final approach**: the grid rows within ``final_leg_factor`` x ``turn_radius_m``
  of the goal (never the committed part) give way to one straight leg to it, when that leg
  keeps clear, so that the last fillet has room and the ship is on the line when it gets
  there (a kinked last 100-200 m let a ship pass the goal 91 m off, outside the one hull
  length that counts as arrived, and then loop for the rest of the run).

The objective (what the paper's tables score) is the optimizer's grid path's; the flyable
path is what ``/plan`` carries and the ship follows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from usv_interfaces_py.domain import pack_vessels
from usv_interfaces_py.grid import Grid
from usv_interfaces_py.scenario import SPEED_MODES
from usv_sim.manoeuvring import steady_turn_radius

from .colregs import RoleKeeper, Roles
from .compliance import CHORD_S, Compliance, predicted_flags, rule_keeping_manoeuvre
from .emergency import HORIZON_S, STEP_S, emergency_path, keeps_clear
from .errors import ReplannerError
from .parameters import TIME_MARGIN_S, TRACKING_ALLOWANCE_M, TURN_RADIUS_FACTOR, default
from .replanner import ESCAPE as FALLBACK_ESCAPE
from .replanner import LEAST_RISK as FALLBACK_LEAST_RISK
from .replanner import NO_FALLBACK, Memory, Replanner, ReplanResult
from .smoothing import clearance_ok, flyable_path

__all__ = ['FlightParams', 'Flight', 'FlightPlanner', 'plan_position', 'vessel_defaults',
           'OUTCOMES', 'NOMINAL', 'COMMITTED', 'KEPT', 'ESCAPE', 'LEAST_RISK', 'RULE_KEEPING',
           'EMERGENCY', 'NO_PLAN',
           'TRACKING_ALLOWANCE_M', 'TURN_RADIUS_FACTOR',
           'TIME_MARGIN_S']

_EMPTY = np.zeros((0, 5))

CRUISE_SPEED = SPEED_MODES[2]


@dataclass(frozen=True)
class FlightParams:
    """How plans are committed to and flown (SPEC §7); lengths [m], times [s of sim time].

    ``commit_horizon_s``: replans start this far ahead on the plan in force (0 = always from
    the USV's state). ``replace_margin``: a new plan must lower the objective by this
    fraction of the plan in force's to replace it. ``deviation_m``: farther than this from
    the plan's position now, the USV is off its plan and the next replan starts from its
    state (default the tracking allowance: beyond it the plan's margins no longer hold).
    ``turn_radius_m``: fillet radius of the flyable path (0 = publish the grid path).
    ``spacing_m``: arc sampling of the fillets. ``final_leg_factor``: the straight final
    approach to the goal replaces the grid rows within this many ``turn_radius_m`` of it
    (0 = only the last grid point joins the goal). ``colregs``: plan each vessel's domain
    by its COLREG role (:mod:`usv_planner.colregs`; False = the paper's symmetric domains).
    """

    commit_horizon_s: float = default('commit_horizon')
    replace_margin: float = default('replace_margin')
    deviation_m: float = default('deviation_limit')
    turn_radius_m: float = 0.0
    spacing_m: float = 10.0
    final_leg_factor: float = 2.0
    colregs: bool = default('colregs')

    def __post_init__(self) -> None:
        for name in ('commit_horizon_s', 'replace_margin', 'deviation_m', 'turn_radius_m',
                     'final_leg_factor'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ReplannerError(f'{name} = {v!r}: must be a finite number >= 0')
        if not (math.isfinite(self.spacing_m) and self.spacing_m > 0):
            raise ReplannerError(f'spacing_m = {self.spacing_m!r}: must be > 0 [m]')


#: The outcomes of one replan (``Flight.outcome``, ``outcome`` in ``/diagnostics``):
#: planned from the USV's own state; from the commit point of the plan in force, whose
#: committed part stays; the plan in force kept; an escape plan (the USV inside an island's
#: margin or a red zone, or outside the bounds); a least-risk plan (no path keeps out of the
#: full ship domains); no plan (nothing published; the plan in force, if any, stays)
NOMINAL, COMMITTED, KEPT, ESCAPE, LEAST_RISK, RULE_KEEPING, EMERGENCY, NO_PLAN = (
    'nominal', 'committed', 'kept', 'escape', 'least_risk', 'rule_keeping', 'emergency',
    'no_plan')
OUTCOMES = (NOMINAL, COMMITTED, KEPT, ESCAPE, LEAST_RISK, RULE_KEEPING, EMERGENCY, NO_PLAN)
_OUTCOME_OF_FALLBACK = {NO_FALLBACK: NOMINAL, FALLBACK_ESCAPE: ESCAPE,
                        FALLBACK_LEAST_RISK: LEAST_RISK}
_REST = -1  # _where_on: less than the commit horizon is left of the plan in force


@dataclass(frozen=True)
class Flight:
    """Outcome of one replan of the closed loop.

    ``path``: the flyable rows ``(t [s], x, y [m], heading [rad], speed [m/s])`` to publish
    (absolute times; empty when there is no plan). ``grid``: the grid plan in force (the
    committed part, then the optimizer's), ``result`` the optimizer's run of this replan.
    ``committed``: planned from the commit point; ``kept``: the plan in force stayed;
    ``corners_kept``: grid corners the smoothing left sharp (clearance);
    ``deviation_m``: distance from the USV to where the plan in force put it now.
    ``roles``: the COLREG roles this replan planned with (None: colregs off).
    ``outcome``: which of :data:`OUTCOMES` this replan took.
    """

    result: ReplanResult
    path: np.ndarray = field(default_factory=lambda: _EMPTY.copy())
    grid: np.ndarray = field(default_factory=lambda: _EMPTY.copy())
    committed: bool = False
    kept: bool = False
    corners_kept: int = 0
    deviation_m: float = math.nan
    roles: Roles | None = None
    outcome: str = NO_PLAN

    @property
    def ok(self) -> bool:
        """True when there is a plan to publish."""
        return len(self.path) > 0

    @property
    def error(self) -> str | None:
        return None if self.ok else (self.result.error or 'no feasible path')


#: [m] the emergency manoeuvre's turn radius when the flight has none (``turn_radius_m`` 0)
DEFAULT_EMERGENCY_RADIUS_M = 300.0


#: before a replan relaxes the COLREG roles (:meth:`FlightPlanner._looser`) it plans once
#: more with them at this many times the optimizer's iterations
RETRY_EFFORT = 4


def plan_position(rows: np.ndarray, t: float) -> tuple[float, float]:
    """Where the plan ``rows`` puts the USV at time ``t`` [s] (linear in time between rows;
    before the first row its position, after the last row the last one)."""
    rows = np.asarray(rows, dtype=np.float64)
    ts = rows[:, 0]
    i = int(np.searchsorted(ts, t, side='right'))
    if i <= 0:
        return float(rows[0, 1]), float(rows[0, 2])
    if i >= len(rows):
        return float(rows[-1, 1]), float(rows[-1, 2])
    t0, t1 = ts[i - 1], ts[i]
    f = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
    return (float(rows[i - 1, 1] + f * (rows[i, 1] - rows[i - 1, 1])),
            float(rows[i - 1, 2] + f * (rows[i, 2] - rows[i - 1, 2])))


def _vessels_s(res: ReplanResult) -> float:
    """[s] the time of the vessels' positions in ``res``'s inputs scenario."""
    return res.start_s if math.isfinite(res.start_s) else res.now_s


class FlightPlanner:
    """The closed loop's planner: owns the plan in force, and picks one named outcome per
    replan (:data:`OUTCOMES`) -- the policy reads top to bottom in :meth:`replan`.

    The :class:`Replanner` it wraps is pure (one optimizer run on the inputs it is given); the
    plan in force, the warm start handed from one replan to the next
    (:class:`usv_planner.replanner.Memory`), the replan counter and the COLREG roles live here.
    """

    def __init__(self, replanner: Replanner, params: FlightParams = FlightParams()) -> None:
        self.replanner = replanner
        self.params = params
        self._current: Flight | None = None
        self._goal: tuple[float, float] | None = None
        self._memory = Memory()
        self._count = 0
        #: the planner's grid (the role keeper lays its guards by it; lead-out legs reach
        #: :data:`LEAD_OUT_CELLS` of it)
        self.grid = Grid.of(replanner.base)
        self.role_keeper = (RoleKeeper(replanner.base.ship_domain, margin_m=replanner.margin_m,
                                       grid=self.grid)
                            if params.colregs else None)
        #: the plans checked against the rules before they are flown (colregs on)
        self.compliance = Compliance() if params.colregs else None
        self._roles: Roles | None = None

    @property
    def current(self) -> Flight | None:
        """The flight in force (the last one with a plan)."""
        return self._current

    def warmup(self) -> float:
        return self.replanner.warmup()

    def replan(self, now_s: float, state, tracks=None, static=None, goal=None, *,
               tracks_stamp_s: float | None = None, index: int | None = None) -> Flight:
        """One replan at sim time ``now_s`` [s] (arguments as :meth:`Replanner.plan`;
        ``index`` defaults to a counter). Which outcome, in order:

        1. the plan in force still applies (same goal, the USV on it, not yet flown) and more
           than ``commit_horizon_s`` of it is left: plan from its commit point
           (:meth:`_from_commit_point`: ``kept`` or ``committed``, or nothing when the part
           before the commit point is no longer clear or nothing better was found);
        2. less than the horizon is left of it: ``kept`` while the rest stays clear
           (:meth:`_rest_of_plan`), else a plan from the USV's state;
        3. otherwise, or when 1 gave nothing: a plan from the USV's state
           (:meth:`_from_state`): ``nominal``, ``escape``, ``least_risk``, ``emergency``
           (nothing planned and the plan in force runs into a red zone: a manoeuvre of
           :mod:`usv_planner.emergency`) or ``no_plan``; when the COLREG roles leave no
           plan or only an escape or least-risk one, once more at more effort, then a stop
           and a wait with the roles (:meth:`_wait`), then with the guards alone, then
           without any role (:meth:`_looser`).

        Then, before the plan is flown: when it would run into a vessel within stage 1 that
        has no COLREG role (no risk on the USV's present course), that vessel gets its role
        (:meth:`RoleKeeper.admit_intended`) and steps 1-3 are decided again from the same
        plan in force. Last, a ``nominal``, ``committed`` or ``kept`` plan is checked
        against the rules (:meth:`_keep_rules`): one that would raise a hard COLREG flag
        gives way to the ``rule_keeping`` manoeuvre of :mod:`usv_planner.compliance`.
        """
        k = self._count if index is None else int(index)
        self._count = k + 1
        if self.role_keeper is not None:
            self.role_keeper.update(now_s, state, tracks, tracks_stamp_s)
            self._roles = self.role_keeper.planning_roles()
        stamp = now_s if tracks_stamp_s is None else tracks_stamp_s

        def ask(t: float, start, effort: int = 1) -> ReplanResult:
            res = self.replanner.plan(t, start, tracks, static, goal, tracks_stamp_s=stamp,
                                      index=k, roles=self._roles, memory=self._memory,
                                      effort=effort)
            self._memory = res.memory
            return res

        goal_t = None if goal is None else (float(goal[0]), float(goal[1]))
        before = (self._current, self._goal, self._memory)
        flight = self._decide(now_s, state, ask, goal_t)
        # look before the leap: a plan that would bring a vessel it has no role for into a
        # risk of collision gives that vessel its role, and the replan is decided again
        # (a few times at most: each round admits at least one vessel)
        while self.role_keeper is not None and flight.ok and self.role_keeper.admit_intended(
                now_s, state, tracks, flight.path, tracks_stamp_s):
            self._current, self._goal, self._memory = before
            self._roles = self.role_keeper.planning_roles()
            flight = self._decide(now_s, state, ask, goal_t)
        if self.compliance is not None and flight.outcome in (NOMINAL, COMMITTED, KEPT):
            flight = self._keep_rules(flight, now_s, state, tracks, stamp)
        return flight

    def _keep_rules(self, flight: Flight, now_s: float, state, tracks, stamp: float
                    ) -> Flight:
        """The plan to fly, checked against the rules (:mod:`usv_planner.compliance`): as
        it is when it raises no hard COLREG flag the USV has not already raised, else the
        fan's ``rule_keeping`` manoeuvre (no plan in force after it: the next replan plans
        from the USV's state and is checked again), else as it is."""
        rk = self.role_keeper
        # the vessels within stage 1 without an encounter in force too (one just ended may
        # not be past the CPA the USV will fly: three_ships_v2p5)
        watches = self.compliance.watches(rk.encounters, state, tracks, stamp, rk.entry)
        if not watches:
            return flight
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        bad = predicted_flags(flight.path, now_s, watches, heading=float(st[2]),
                              position=(float(st[0]), float(st[1])))
        if not bad:
            return flight
        res = flight.result
        sc = res.inputs_scenario
        if sc is None:
            return flight
        (x0, y0), (x1, y1) = (plan_position(flight.path, t) for t in (now_s, now_s + CHORD_S))
        chord = math.hypot(x1 - x0, y1 - y0)
        course = math.atan2(y1 - y0, x1 - x0) if chord > 1.0 else float(st[2])
        speed = max(chord / CHORD_S, 1.0)
        m = rule_keeping_manoeuvre(sc, state, now_s, _vessels_s(res), watches,
                                   plan_course=course, plan_speed=speed,
                                   turn_radius_m=self._manoeuvre_radius(),
                                   margin_m=self.replanner.margin_m)
        if m is None:
            return flight
        mrows, mcourse, mspeed = m
        what = '; '.join(f'V{v} {", ".join(c)}' for v, c in sorted(bad.items()))
        note = (f'rule keeping: the plan would raise {what}; the USV steers '
                f'{(90.0 - math.degrees(mcourse)) % 360.0:.0f} deg (compass) at '
                f'{mspeed:.1f} m/s')
        self._current = None
        return Flight(result=replace(res, warnings=(*res.warnings, note)), path=mrows,
                      deviation_m=flight.deviation_m, roles=self._roles, outcome=RULE_KEEPING)

    def _decide(self, now_s: float, state, ask, goal_t) -> Flight:
        """The outcome of one replan (:meth:`replan`'s steps 1-3) with ``self._roles``."""
        cur = self._current if goal_t == self._goal else None
        dev, commit = self._where_on(cur, now_s, state, goal_t)
        flight = None
        if commit == _REST:
            flight = self._rest_of_plan(cur, ask(now_s, state), now_s, dev, state)
        elif commit is not None:
            flight = self._from_commit_point(cur, commit, ask, now_s, dev)
        if flight is None:
            res = ask(now_s, state)
            if (not res.ok or res.fallback) and self._roles is not None:
                res = self._looser(res, ask, now_s, state)
            flight = self._from_state(res, goal_t, dev, state)
        return flight

    def _looser(self, res: ReplanResult, ask, now_s: float, state) -> ReplanResult:
        """Safety before seamanship: when the roles (their domains, guards, speed hold or
        speed cap) leave no plan, or only an escape or least-risk one, plan once more with
        them at :data:`RETRY_EFFORT` times the iterations, then with looser roles
        (:meth:`Roles.looser`: the guards alone, then none; a stop with the roles' domains,
        :meth:`_wait`, before the first tier that drops them) and fly the first nominal plan;
        else the first plan of all, if the roles left none. ``self._roles`` ends as the
        roles of the result returned."""
        if self._roles.strict and RETRY_EFFORT > 1:
            # search harder before relaxing the rules: the roles' plan is often there, and
            # 50 iterations missed it (the suite's 8 m/s crosser: 3 of 16 seeds crossed ahead)
            again = ask(now_s, state, RETRY_EFFORT)
            if again.ok and not again.fallback:
                return again
            if again.ok and not res.ok:
                res = again
        best, best_roles = res, self._roles
        strict, waited = self._roles, False
        for roles in self._roles.looser():
            if not waited and not _same_domains(roles, strict):
                # give way by stopping (Rule 8(e)) before the rules' domains are dropped
                waited = True
                stopped = self._wait(ask, now_s, state)
                if stopped is not None:
                    return stopped
            self._roles = roles
            free = ask(now_s, state)
            if free.ok and not free.fallback:
                return free
            if free.ok and not best.ok:
                best, best_roles = free, roles
        self._roles = best_roles
        return best

    def _wait(self, ask, now_s: float, state) -> ReplanResult | None:
        """A plan that stops where the USV can (:func:`brake_distance` ahead) and waits
        there :data:`WAITS_S` before it goes on, planned with ``self._roles`` from the
        stopped USV at the end of the wait: the first whose plan is nominal and whose stop
        keeps clear, else None."""
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        if st.size < 4 or not np.all(np.isfinite(st[:4])):
            return None
        x, y, yaw, u = (float(v) for v in st[:4])
        d = brake_distance(u)
        sx, sy = x + d * math.cos(yaw), y + d * math.sin(yaw)
        for wait in WAITS_S:
            t1 = now_s + wait
            res = ask(t1, [sx, sy, yaw, 0.0, 0.0, 0.0])
            if not res.ok or res.fallback:
                continue
            rows = self._joined(res, (sx, sy))  # from the stop itself on to the plan
            if rows is None:
                continue
            rows = np.vstack([[now_s, sx, sy, yaw, 0.0], rows])
            if not _Clearance.of(res).clear(rows[:3]):
                continue
            note = f'gives way by stopping: waits {wait:g} s at ({sx:.0f}, {sy:.0f}) m'
            return replace(res, path=rows, now_s=now_s, warnings=(*res.warnings, note))
        return None

    def _joined(self, res: ReplanResult, point) -> np.ndarray | None:
        """``res``'s plan starting at ``point`` (x, y) [m]: as it is when it starts there
        (within 1 cm), else from the point on a straight leg to it (:func:`_lead_out`; the
        optimizer starts at the grid node nearest the point); None when no leg joins."""
        x, y = point
        rows = res.path
        if math.hypot(rows[0, 1] - x, rows[0, 2] - y) > 0.01:
            rows = _lead_out(rows, point, _Clearance.of(res), self.grid.resolution)
        return rows if math.hypot(rows[0, 1] - x, rows[0, 2] - y) <= 0.01 else None

    # --- the outcomes -----------------------------------------------------------------
    def _where_on(self, cur: Flight | None, now_s: float, state, goal_t
                  ) -> tuple[float, int | None]:
        """(deviation [m] from the plan in force, its commit row): the index of the first
        grid row at or after ``now + commit_horizon_s``, :data:`_REST` when less than the
        horizon is left of a plan that ends at the goal, None to plan anew (no plan in force,
        commitment off, the USV off its plan, the plan flown, or it ends short of the goal)."""
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        if cur is None or self.params.commit_horizon_s <= 0 or st.size < 2 \
                or not np.all(np.isfinite(st[:2])):
            return math.nan, None
        px, py = plan_position(cur.path, now_s)
        dev = math.hypot(float(st[0]) - px, float(st[1]) - py)
        if dev > self.params.deviation_m or now_s >= cur.path[-1, 0]:
            return dev, None
        ts = cur.grid[:, 0]
        later = np.flatnonzero(ts >= now_s + self.params.commit_horizon_s)
        if later.size and later[0] < len(ts) - 1:
            return dev, int(later[0])
        at_goal = goal_t is not None and math.hypot(
            cur.path[-1, 1] - goal_t[0], cur.path[-1, 2] - goal_t[1]) < 1.0
        return dev, (_REST if at_goal else None)

    def _rest_of_plan(self, cur: Flight, res: ReplanResult, now_s: float,
                      dev: float, state) -> Flight:
        """Less than the horizon left: fly the rest while it stays clear on the latest inputs
        (``kept``), else the plan from the USV itself (``res``)."""
        if not res.ok or self._still_clear(cur, res, now_s):
            return self._keep(cur, replace(res, error=res.error or 'less than the commit '
                                           'horizon left: plan kept'), dev)
        return self._fly(res, res.path, committed=False, dev=dev, origin=_origin(res, state))

    def _from_commit_point(self, cur: Flight, commit: int, ask, now_s: float,
                           dev: float) -> Flight | None:
        """Plan from the commit row of the plan in force. ``kept`` while the plan in force is
        clear and the new plan is not better by ``replace_margin`` of its objective (or is an
        escape or least-risk plan, or there is none); ``committed`` (the plan in force up to
        the commit row, then the new plan) when the new plan is better or the plan in force
        broke; None (plan from the USV's state) when the latest tracks put a red zone on the
        part before the commit point (a vessel turned), or the plan in force broke and
        nothing but an escape plan was found from its commit point."""
        row = cur.grid[commit]
        res = ask(float(row[0]), [row[1], row[2], row[3], row[4], 0.0, 0.0])
        if not self._committed_clear(cur, res, now_s, float(row[0])):
            return None
        if res.ok:
            # a commit row off the grid (a stop where the braking ends, :meth:`_wait`)
            rows = self._joined(res, (float(row[1]), float(row[2])))
            res = (replace(res, path=np.zeros((0, 5)), feasible=False,
                           error='no plan joins the commit point') if rows is None
                   else replace(res, path=rows))
        old_obj, old_ok = (self.replanner.evaluate(res.scenario, cur.grid[commit:])
                           if res.scenario is not None else (math.nan, False))
        # a plan made under other COLREG roles (an encounter began or ended since) has no
        # claim to hysteresis: any better plan replaces it
        margin = self.params.replace_margin if _same_roles(cur.roles, self._roles) else 0.0
        improves = not old_ok or res.objective < old_obj - margin * abs(old_obj)
        if res.ok and not res.escape and improves:
            first = _row_at(cur.grid, now_s)
            grid = np.vstack([cur.grid[first:commit], res.path])
            return self._fly(res, grid, committed=True, dev=dev, keep=commit - first)
        if old_ok:
            return self._keep(cur, res, dev)
        return None

    def _from_state(self, res: ReplanResult, goal_t, dev: float, state) -> Flight:
        """The plan from the USV's own state: flown when there is one (``nominal``,
        ``escape`` or ``least_risk`` by how it was planned); else, when the plan in force
        (if any) no longer keeps clear of the vessels' red zones, the ``emergency``
        manoeuvre (:func:`usv_planner.emergency.emergency_path`), and otherwise
        ``no_plan``: the plan in force, if any, stays in force."""
        if not res.ok:
            flight = self._emergency(res, res.now_s, state, dev)
            if flight is not None:
                return flight
            return Flight(result=res, deviation_m=dev, roles=self._roles, outcome=NO_PLAN)
        self._goal = goal_t
        return self._fly(res, res.path, committed=False, dev=dev, origin=_origin(res, state))

    def _manoeuvre_radius(self) -> float:
        """[m] the turn radius of the emergency and rule-keeping manoeuvres."""
        return self.params.turn_radius_m or DEFAULT_EMERGENCY_RADIUS_M

    def _emergency(self, res: ReplanResult, now_s: float, state, dev: float
                   ) -> Flight | None:
        """The emergency manoeuvre of a replan that found no plan, when the plan in force
        would run into a vessel's red zone (or there is none) within the manoeuvre's
        horizon; None when it keeps clear or there is nothing to judge it on. It is
        published like a plan, and no plan is in force after it: the next replan plans
        from the USV's state."""
        sc = res.inputs_scenario
        if sc is None or not sc.vessels:
            return None
        t0 = _vessels_s(res)
        cur = self._current
        if cur is not None and len(cur.path) >= 2:
            ts = np.arange(now_s, min(now_s + HORIZON_S, float(cur.path[-1, 0])), STEP_S)
            rows = np.column_stack([ts, np.interp(ts, cur.path[:, 0], cur.path[:, 1]),
                                    np.interp(ts, cur.path[:, 0], cur.path[:, 2])])
            if keeps_clear(sc, rows, t0):
                return None
        m = emergency_path(sc, state, now_s, t0, turn_radius_m=self._manoeuvre_radius())
        if m is None:
            return None
        self._current = None
        return Flight(result=replace(res, warnings=(*res.warnings, m.describe())),
                      path=m.rows, deviation_m=dev, roles=self._roles, outcome=EMERGENCY)

    @staticmethod
    def _still_clear(cur: Flight, res: ReplanResult, now_s: float) -> bool:
        """Whether the rest of the flight in force keeps clear of the islands + margins and
        of the predicted red zones of ``res``'s planning scenario (the latest inputs)."""
        rest = cur.path[_row_at(cur.path, now_s):]
        if res.scenario is None or len(rest) < 2:
            return True
        return _Clearance.of(res).clear(rest)

    def _committed_clear(self, cur: Flight, res: ReplanResult, now_s: float,
                         commit_s: float) -> bool:
        """Whether the flight in force, from now to the commit point, keeps clear of the
        islands + margins and of the predicted red zones on the latest inputs (the full
        planning domains, not the escape or least-risk ones)."""
        if res.inputs_scenario is None:
            return True
        rows = cur.path[_row_at(cur.path, now_s):_row_at(cur.path, commit_s) + 2]
        if len(rows) < 2:
            return True
        sc = self.replanner.planning_view(res.inputs_scenario, self._roles)
        return _Clearance.of_scenario(sc, _vessels_s(res)).clear(rows)

    def _keep(self, cur: Flight, res: ReplanResult, dev: float) -> Flight:
        flight = Flight(result=res, path=cur.path, grid=cur.grid, committed=cur.committed,
                        kept=True, corners_kept=cur.corners_kept, deviation_m=dev,
                        roles=self._roles, outcome=KEPT)
        self._current = flight
        self._memory = self.replanner.seeded(self._memory, cur.grid)
        return flight

    def _fly(self, res: ReplanResult, grid: np.ndarray, *, committed: bool,
             dev: float, keep: int = 0, origin=None) -> Flight:
        """Publishable flight of ``grid`` (its first ``keep`` rows are the committed part,
        then the replan's start row); a plan from the USV's state (``origin``, its (x, y))
        starts where the USV is (:func:`_lead_out`)."""
        P = self.params
        c = _Clearance.of(res)
        corners = 0
        grid = np.array(grid, dtype=np.float64)
        if origin is not None:
            grid = _lead_out(grid, origin, c, self.grid.resolution)
        # the leg to the goal itself joins the grid rows before smoothing, so that the corner
        # where it starts gets its fillet like any other
        legs = _to_goal(grid, res.scenario.goal, c,
                        final_leg_m=P.final_leg_factor * P.turn_radius_m, keep=keep)
        if P.turn_radius_m > 0 and len(legs) > 2:
            path, corners = flyable_path(legs, P.turn_radius_m, *c.args,
                                         spacing_m=P.spacing_m, t0=c.t0)
        else:
            path = legs
        path = _drop_repeats(path)
        outcome = COMMITTED if committed else _OUTCOME_OF_FALLBACK[res.fallback]
        flight = Flight(result=res, path=path, grid=np.array(grid, dtype=np.float64),
                        committed=committed, corners_kept=int(corners), deviation_m=dev,
                        roles=self._roles, outcome=outcome)
        self._current = flight
        self._memory = self.replanner.seeded(self._memory, flight.grid)
        return flight


class _Clearance(NamedTuple):
    """What a path is clearance-checked against for one replan result: its planning
    scenario's islands and safety distance (+ the planner's margin), its predicted vessels
    (positions at ``t0`` [s]) and their zones."""

    args: tuple  # static_obstacles, margin, packed vessels, zone_p, blue2, green2
    t0: float

    @classmethod
    def of(cls, res: ReplanResult) -> _Clearance:
        return cls.of_scenario(res.scenario, _vessels_s(res))

    @classmethod
    def of_scenario(cls, sc, t0: float) -> _Clearance:
        d = sc.ship_domain
        args = (sc.static_obstacles, d.usv_safety_distance, pack_vessels(sc.vessels, d),
                np.array([d.p_red, d.p_blue, d.p_green]), d.blue_scale ** 2, d.green_scale ** 2)
        return cls(args, t0)

    def ok(self, rows: np.ndarray) -> np.ndarray:
        """Per segment of ``rows``: whether it keeps clear."""
        return clearance_ok(rows, *self.args, t_offset=self.t0)

    def clear(self, rows: np.ndarray) -> bool:
        return bool(self.ok(rows).all())


#: [s] how long a plan that gives way by stopping waits (:meth:`FlightPlanner._wait`), tried
#: in order
WAITS_S = (60.0, 120.0, 240.0)
#: (surge speed [m/s], distance [m]) CyberShip II runs on after its plan asks it to stop
#: (full astern, usv_sim.guidance.BRAKE_SPEED), measured in the simulator at full scale
_BRAKE = ((0.0, 0.0), (2.5, 30.0), (5.0, 75.0), (7.5, 131.0))


def brake_distance(u: float) -> float:
    """[m] how far the USV runs on at surge speed ``u`` [m/s] once asked to stop."""
    us, ds = zip(*_BRAKE)
    return float(np.interp(max(u, 0.0), us, ds, right=ds[-1] * (u / us[-1]) ** 2))


def _same_domains(a: Roles, b: Roles) -> bool:
    """Whether ``a`` plans every vessel as ``b`` does: the same roles, speed settings and
    number of side guards (the port guards may differ: the guards along the course instead
    of turned ones, :meth:`Roles.looser`'s first tier; so roles of port guards alone, a
    head-on met inside the close stage, get no stop before they are relaxed)."""
    return (a.by_id == b.by_id and a.speed_mode == b.speed_mode and a.max_mode == b.max_mode
            and len(a.side) == len(b.side))


def _same_roles(a: Roles | None, b: Roles | None) -> bool:
    """Whether two replans planned with the same COLREG roles (ids, roles, port guards,
    speed hold)."""
    if a is None or b is None:
        return a is b
    return (a.by_id == b.by_id and len(a.extra) == len(b.extra)
            and a.speed_mode == b.speed_mode and a.max_mode == b.max_mode)


def _drop_repeats(path: np.ndarray) -> np.ndarray:
    """``path`` without rows that repeat the row before (within 1 cm and 1 us; the later one
    stays, except after the start row):
    the smoothing can emit a fillet's end and the next leg's start as two such rows, and a
    /plan with two poses at one stamp is refused by the simulator (each pose needs its
    arrival time); a stop (same place, later stamp) stays."""
    if len(path) < 2:
        return path
    keep = np.ones(len(path), dtype=bool)
    prev = 0
    for i in range(1, len(path)):
        if (path[i, 0] - path[prev, 0] < 1e-6
                and math.hypot(path[i, 1] - path[prev, 1], path[i, 2] - path[prev, 2]) < 0.01):
            if prev == 0:  # the start row stays (the plan starts where the USV is)
                keep[i] = False
                continue
            keep[prev] = False  # the later row stays: its heading, and the goal at the end
        prev = i
    return path[keep]


def _row_at(rows: np.ndarray, t: float) -> int:
    """Index of the last row stamped at or before ``t`` (0 before the first)."""
    return max(0, int(np.searchsorted(rows[:, 0], t, side='right')) - 1)


#: a plan from the USV's state leaves it on a straight leg to a grid row at most this many
#: grid cells away (:func:`_lead_out`)
LEAD_OUT_CELLS = 5.0
#: the rows that leg replaces lie within this many grid cells of it
LEAD_OUT_TOLERANCE_CELLS = 0.5


def _origin(res: ReplanResult, state) -> tuple[float, float] | None:
    """The USV's (x, y) of a plan from its state, None for one with a lead-in row (from
    outside the planning bounds: that row is the USV's already) or a state without one."""
    st = np.asarray(state, dtype=np.float64).reshape(-1)
    if st.size < 2 or not np.all(np.isfinite(st[:2])) or res.path is None \
            or (math.isfinite(res.start_s) and res.start_s != res.now_s):
        return None
    return float(st[0]), float(st[1])


def _lead_out(rows: np.ndarray, origin, clearance: _Clearance, resolution: float
              ) -> np.ndarray:
    """A plan from the USV's state starting where the USV is: the optimizer starts at the
    grid node nearest it (up to 0.7 cells off) along the grid direction nearest its heading
    (up to 13 deg off), so its first legs steered a USV up to 17 deg to one side and back,
    what the COLREG judge reads as a first alteration to port (random worlds: 9 deg of
    heading quantisation, then 200 m along the wrong line). Rows ``0..j-1`` are replaced by
    the USV's own position, which flies straight to row ``j``: the farthest row within
    :data:`LEAD_OUT_CELLS` whose leg passes every row it replaces within
    :data:`LEAD_OUT_TOLERANCE_CELLS`, at one speed (no stop, no speed change), keeps clear,
    and leaves every later segment that was clear clear (its rows move by the time the
    straight leg gains or loses). Without such a row, ``rows`` as they are."""
    n = len(rows)
    if n < 2:
        return rows
    x0, y0 = origin
    reach, tol = LEAD_OUT_CELLS * resolution, LEAD_OUT_TOLERANCE_CELLS * resolution
    before = clearance.ok(rows)
    for j in range(n - 1, 0, -1):
        dx, dy = rows[j, 1] - x0, rows[j, 2] - y0
        dist = math.hypot(dx, dy)
        speed = rows[j, 4]
        if dist > reach or dist < 1.0 or speed <= 0 or np.any(rows[1:j + 1, 4] != speed):
            continue
        ux, uy = dx / dist, dy / dist
        off = np.abs((rows[:j, 1] - x0) * uy - (rows[:j, 2] - y0) * ux)
        if np.any(off > tol):
            continue
        out = np.vstack([[rows[0, 0], x0, y0, math.atan2(dy, dx), rows[0, 4]], rows[j:]])
        out[1:, 0] += rows[0, 0] + dist / speed - rows[j, 0]
        after = clearance.ok(out)
        if after[0] and np.all(after[1:] | ~before[j:]):
            return out
    return rows


def _to_goal(path: np.ndarray, goal, clearance: _Clearance, *, final_leg_m: float = 0.0,
             keep: int = 0) -> np.ndarray:
    """``path`` ending at the goal itself on a straight final approach (the optimizer stops
    at a grid point of the goal region, which is the goal itself only when the goal lies on
    the grid).

    The rows after the last one farther than ``final_leg_m`` from the goal (never rows
    ``0..keep``: the committed part and the replan's start) are replaced by one straight leg
    from that row to the goal, flown at the speed of the first row it replaces; when that leg
    does not keep clear, the next row is tried, down to the last grid point (the leg from it
    alone is what ``final_leg_m = 0`` gives); when none keeps clear, ``path`` as it is.
    """
    gx, gy = goal
    if math.hypot(gx - path[-1, 1], gy - path[-1, 2]) < 1.0:
        return path
    n = len(path)
    keep = min(max(int(keep), 0), n - 1)
    d = np.hypot(path[:, 1] - gx, path[:, 2] - gy)
    far = np.flatnonzero(d[keep:] > final_leg_m)  # with 0: every row (the last is > 1 m off)
    first = keep + int(far[-1]) if far.size else keep
    moving = path[1:, 4][path[1:, 4] > 0]
    fallback = float(moving[-1]) if moving.size else SPEED_MODES[1]
    for j in range(first, n):
        x, y = path[j, 1], path[j, 2]
        dist = math.hypot(gx - x, gy - y)
        if dist < 1.0:
            return path[:j + 1]
        speed = float(path[j + 1, 4]) if j + 1 < n and path[j + 1, 4] > 0 else fallback
        row = np.array([[path[j, 0] + dist / speed, gx, gy, math.atan2(gy - y, gx - x),
                         speed]])
        if clearance.clear(np.vstack([path[j:j + 1], row])):
            return np.vstack([path[:j + 1], row])
    return path


def vessel_defaults(params, *, tracking_allowance_m: float = TRACKING_ALLOWANCE_M
                    ) -> tuple[float, float]:
    """(planning margin [m], fillet radius [m]) for a vessel: half its hull length plus the
    tracking allowance (:data:`TRACKING_ALLOWANCE_M`), and :data:`TURN_RADIUS_FACTOR` x its
    steady turning radius at cruise (``usv_sim.manoeuvring.steady_turn_radius``)."""
    half_length = 0.5 * params.length * params.scale_lambda
    return (half_length + float(tracking_allowance_m),
            TURN_RADIUS_FACTOR * steady_turn_radius(params, CRUISE_SPEED))
