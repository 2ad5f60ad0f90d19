"""Receding-horizon replanning: one optimizer run per replan, warm-started from the last one.

ROS-free (no rclpy): the planner node turns messages into arrays and calls
:meth:`usv_planner.flight.FlightPlanner.replan`, which calls :meth:`Replanner.plan`; tests and
the replay tool call it directly.

Each replan builds a per-replan scenario from the base scenario (bounds, grid resolution,
ship domain, weights, optimizer parameters) with ``dataclasses.replace``:

* start  <- the USV state ``[x, y, yaw, u, v, ...]`` (heading = yaw; speed mode nearest
  ``hypot(u, v)``),
* vessels <- the tracks ``(n, 7)`` ``[x, y, vx, vy, length, beam, id]`` (heading =
  ``atan2(vy, vx)``, speed = ``hypot(vx, vy)``), moved at constant velocity from their
  stamp to the replan time,
* static obstacles <- ``/obstacles/static`` rows ``[x, y, radius]`` (or the scenario's),
* goal <- ``(x, y)``.

Pure: :meth:`Replanner.plan` keeps nothing between calls. What one replan hands to the next
-- its warm start, a :class:`Memory` -- comes back in the result (``result.memory``) and the
caller passes it to the next call (:class:`usv_planner.flight.FlightPlanner` owns it, with the
plan in force). Warm start: the pheromone (``tau``, ``tau_v``) of the previous optimizer run is
carried over while the goal, the static obstacles and the grid stay the same, and the seed
path's suffix (the plan in force, or the last feasible run) from the grid node of the current
position is offered as a seed path (row 0 gets the current heading and speed mode; if that
breaks the turn limit the kernel rejects it as infeasible). Seeds: replan ``k`` runs with
``seed + k``, so a run is reproducible; with a wall ``time_budget_s`` the iteration count
depends on the machine and it is not.

Escape (``escape_scale`` > 0, :mod:`usv_planner.escape`): a USV already inside an island's
safety margin, a vessel's red zone or just outside the bounds gets a plan out of it; and when
no path keeps out of the ship domains at all, the replan falls back to the *least-risk plan*,
one that keeps out of smaller domains (``escape_scale``, then its square). Such results are
``escape=True`` with a warning. Anything else that cannot be planned (bad input, a goal that
cannot be reached) stays an error.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from usv_interfaces_py.grid import Grid, nearest_mode
from usv_interfaces_py.scenario import SPEED_MODES, Scenario, ScenarioError, Vessel
from usv_interfaces_py.tracks import Track

from . import escape
from ._kernels import I_START
from .cost import C_FEASIBLE, C_OF
from .errors import ReplannerError
from .grid import are_neighbours, nearest_direction
from .inputs import check_odom, check_static, check_tracks
from .optimizers import ALGORITHMS, PlanResult, Steps, WarmStart, evaluate_steps, plan
from .parameters import default
from .problem import PlanningError, Problem, build_problem, energy_table

__all__ = ['Memory', 'ReplanResult', 'Replanner',
           'ReplannerError', 'path_heading_ok', 'rows_to_steps', 'NO_FALLBACK', 'ESCAPE',
           'LEAST_RISK']

_NAN = float('nan')


class _Planned(NamedTuple):
    """What :meth:`Replanner._planned_scenario` decided for one replan."""

    scenario: Scenario | None  # what the optimizer plans on (None: ``error``)
    error: str | None
    warnings: list
    dropped: int
    lead_in: tuple | None  # the USV's row (t, x, y, heading, speed) when outside the bounds
    note: str | None  # the escape warning, or None
    inputs: Scenario | None  # the scenario before escape margins
    start_s: float  # time of the scenario's start [s] (later than now with a lead-in)


#: what a replan fell back to (``ReplanResult.fallback``): nothing, the escape margins (the
#: USV inside an island's margin or a red zone, or outside the bounds), or the least-risk
#: plan (no path keeps out of the full ship domains)
NO_FALLBACK, ESCAPE, LEAST_RISK = '', 'escape', 'least_risk'


#: [grid cells] the longest step of the 16 grid directions (a knight's move: sqrt 5)
_LONGEST_STEP_CELLS = 2.3


@dataclass(frozen=True)
class Memory:
    """What one replan hands to the next (its warm start); the caller keeps it.

    ``tau``, ``tau_v``: the pheromone of the last optimizer run, for the problem ``key``
    (bounds, grid, goal, static obstacles: a new key starts afresh). ``steps``, ``times``:
    the seed path -- grid steps and their absolute times [s] -- of the plan in force (see
    :meth:`Replanner.seeded`) or of the last feasible optimizer run; None before any plan.
    """

    tau: np.ndarray | None = field(default=None, repr=False)
    tau_v: np.ndarray | None = field(default=None, repr=False)
    key: bytes | None = field(default=None, repr=False)
    steps: Steps | None = field(default=None, repr=False)
    times: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class ReplanResult:
    """Outcome of one replan.

    ``path`` rows are ``[t, x, y, heading, speed]`` with ``t`` ABSOLUTE [s] (``now_s`` +
    the plan's own time); empty when there is no plan. ``error`` says why there is no plan
    (bad input, unreachable goal, no feasible path); ``warnings`` list what the plan had to
    give way on (escape margins, a lead-in from outside the bounds, a least-risk plan).
    """

    index: int
    now_s: float
    seed: int
    algorithm: str
    iterations: int
    path: np.ndarray
    feasible: bool
    objective: float = _NAN
    terms: dict = field(default_factory=dict)
    runtime_s: float = 0.0
    error: str | None = None
    warnings: tuple[str, ...] = ()
    n_tracks: int = 0
    n_dropped_tracks: int = 0
    warm_path: bool = False  # a suffix of the previous path was offered as a seed path
    warm_path_feasible: bool = False  # ... and it was feasible in the new problem
    escape: bool = False  # planned with the escape margins (see Replanner's escape_scale)
    fallback: str = NO_FALLBACK  # NO_FALLBACK, ESCAPE or LEAST_RISK (``escape`` for either)
    #: time of the optimizer's start [s] (``now_s``, later with a lead-in row): the time the
    #: planned scenario's vessel positions refer to
    start_s: float = _NAN
    #: the scenario of the inputs before any escape margins (what markers should draw);
    #: ``scenario`` is what the optimizer planned on
    inputs_scenario: Scenario | None = field(default=None, repr=False)
    scenario: Scenario | None = field(default=None, repr=False)
    #: the warm start for the next replan (pass it to :meth:`Replanner.plan`)
    memory: Memory = field(default_factory=Memory, repr=False)

    @property
    def ok(self) -> bool:
        """True when there is a feasible plan to publish."""
        return self.error is None and self.feasible


def rows_to_steps(problem: Problem, rows: np.ndarray) -> Steps:
    """Path rows ``[t, x, y, heading, speed]`` back to grid steps (node, direction, mode).

    Exact for rows the optimizers produced (nodes, grid headings and speed modes).
    """
    rows = np.asarray(rows, dtype=np.float64)
    node = np.array([problem.node_of(x, y) for x, y in rows[:, 1:3]], dtype=np.int64)
    dirs = np.array([nearest_direction(h) for h in rows[:, 3]], dtype=np.int64)
    modes = np.array([nearest_mode(problem.speeds, v) for v in rows[:, 4]],
                     dtype=np.int64)
    return Steps(node, dirs, modes)


class Replanner:
    """Plans from the current state every time :meth:`plan` is called; keeps no state of its
    own between calls (the warm start travels in :class:`Memory`).

    Args:
        base_scenario: bounds, grid resolution, ship domain, weights and optimizer
            parameters (its start, goal and vessels are replaced at every replan).
        algorithm: one of :data:`usv_planner.optimizers.ALGORITHMS`.
        iterations_per_replan: optimizer iterations per replan; None = the scenario's (the
            paper's offline budget, far more than a replan needs).
        time_budget_s: wall-clock budget per replan [s]; when > 0 it replaces
            ``iterations_per_replan`` (runs in chunks until the budget is spent; not
            reproducible across machines).
        seed: replan ``k`` uses ``seed + k``.
        use_scenario_obstacles: plan around the scenario's static obstacles when
            :meth:`replan` gets ``static=None``.
        backend: ``'numba'`` or ``'python'``.
        escape_scale: when the USV is already inside a static obstacle's safety margin, a
            vessel's red zone or just outside the bounds, plan the way out (see the module
            docstring; vessel domains sized with this fraction of t_sample, r_min and
            dislimit), marked ``escape=True`` with a warning, instead of no plan. 0 = off.
        margin_m: the planner's own margin [m] (SPEC §7: the hull's footprint plus a tracking
            allowance), added to the scenario's safety distance for planning only: every
            island radius and every domain axis grows by it (eq. 10-15 with SD + margin).
            The inputs' scenario (``inputs_scenario``, what the simulator judges with) keeps
            the scenario's own safety distance.
        time_margin_s: the planner's schedule-slip margin [s], planning only like
            ``margin_m``: each vessel's domain grows fore and aft by its speed times this, so
            that a USV some seconds off its plan's schedule still clears a domain the plan
            crossed ahead of or behind (the ship needs 24-29 s to change speed, SPEC §6).

    The defaults are ``planner_node``'s (:mod:`usv_planner.parameters`), except ``margin_m``,
    which depends on the vessel: :func:`usv_planner.config.planner_for` builds the whole
    planner the node runs.
    """

    def __init__(self, base_scenario: Scenario, *, algorithm: str = default('algorithm'),
                 iterations_per_replan: int | None = default('iterations'),
                 time_budget_s: float = default('time_budget'), seed: int = default('seed'),
                 use_scenario_obstacles: bool = default('use_scenario_obstacles'),
                 backend: str = 'numba', escape_scale: float = default('escape_scale'),
                 margin_m: float = 0.0, time_margin_s: float = default('time_margin')) -> None:
        if algorithm not in ALGORITHMS:
            raise ReplannerError(f'algorithm = {algorithm!r}: must be one of '
                                 f'{", ".join(ALGORITHMS)}')
        iters = base_scenario.optimizer.iterations if iterations_per_replan is None \
            else int(iterations_per_replan)
        if iters < 1:
            raise ReplannerError(f'iterations_per_replan = {iterations_per_replan!r}: must be >= 1')
        if not (math.isfinite(time_budget_s) and time_budget_s >= 0):
            raise ReplannerError(f'time_budget_s = {time_budget_s!r}: must be >= 0')
        if not (math.isfinite(escape_scale) and 0.0 <= escape_scale <= 1.0):
            raise ReplannerError(f'escape_scale = {escape_scale!r}: must be in [0, 1]')
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise ReplannerError(f'margin_m = {margin_m!r}: must be a finite number >= 0 [m]')
        self.escape_scale = float(escape_scale)
        self.margin_m = float(margin_m)
        if not (math.isfinite(time_margin_s) and time_margin_s >= 0.0):
            raise ReplannerError(f'time_margin_s = {time_margin_s!r}: must be a finite number '
                                 '>= 0 [s]')
        self.time_margin_s = float(time_margin_s)
        self.base = base_scenario
        self.algorithm = algorithm
        self.iterations = iters
        self.time_budget_s = float(time_budget_s)
        self.seed = int(seed)
        self.use_scenario_obstacles = use_scenario_obstacles
        self.backend = backend
        self._energy = energy_table(base_scenario)  # a table of the vessel: never changes

    # --- public -----------------------------------------------------------------------
    def warmup(self) -> float:
        """Plan a tiny problem once so numba compiles (or loads its cache); returns [s]."""
        t0 = time.perf_counter()
        b = self.base
        res = b.grid_resolution
        x0, y0 = b.bounds[0], b.bounds[2]
        size = 8 * res
        tiny = replace(
            b, bounds=(x0, x0 + size, y0, y0 + size), start=(x0 + res, y0 + 4 * res, 0.0, 5.0),
            goal=(x0 + 7 * res, y0 + 4 * res), static_obstacles=np.zeros((0, 3)),
            vessels=(Vessel(0, x0 + 4 * res, y0 + size + 4 * res, -math.pi / 2, 2.5, 1.0, 1.0),),
            optimizer=replace(b.optimizer, population=max(2, b.optimizer.n_q * b.optimizer.n_best
                                                           + 1), max_steps=0))
        problem = build_problem(tiny, energy=self._energy)
        r = plan(problem, self.algorithm, iterations=2, seed=0, backend=self.backend)
        if r.steps is not None:
            evaluate_steps(problem, r.steps)
            r2 = plan(problem, self.algorithm, iterations=1, seed=1, backend=self.backend,
                      warm=r.warm)
            del r2
        return time.perf_counter() - t0

    def scenario_for(self, state, tracks, static, goal, *, now_s: float = 0.0,
                     tracks_stamp_s: float | None = None, check_start: bool = True
                     ) -> tuple[Scenario | None, str | None, list[str], int]:
        """The per-replan scenario, or ``(None, error, warnings, 0)``.

        Returns ``(scenario, error, warnings, n_dropped_tracks)``. The inputs are checked by
        the one input policy of :mod:`usv_planner.inputs` (the node's schedule has checked
        them already): a set with one bad row is refused whole, an error, never planned on in
        part, so ``n_dropped_tracks`` is always 0. With ``check_start`` a USV
        inside a static obstacle's safety margin is an error too
        (:func:`usv_planner.escape.start_conflict`).
        """
        warnings: list[str] = []
        b = self.base
        x_min, x_max, y_min, y_max = b.bounds
        st = np.asarray(state, dtype=np.float64).reshape(-1)
        if st.size < 3:
            return None, f'odometry has {st.size} values; need at least [x, y, yaw]', warnings, 0
        if not np.all(np.isfinite(st[:5] if st.size >= 5 else st)):
            return None, f'odometry is not finite: {np.round(st, 3).tolist()}', warnings, 0
        if st.size == 6:
            why = check_odom(st)
            if why is not None:
                return None, f'odometry refused: {why}', warnings, 0
        x, y, yaw = float(st[0]), float(st[1]), float(st[2])
        speed = float(math.hypot(st[3], st[4])) if st.size >= 5 else SPEED_MODES[2]
        if not (x_min <= x <= x_max and y_min <= y <= y_max):
            return None, (f'USV position ({x:.1f}, {y:.1f}) is outside the planning bounds '
                          f'{list(b.bounds)}'), warnings, 0
        if goal is None:
            return None, 'no goal: set goal_x/goal_y or publish /goal_pose', warnings, 0
        gx, gy = float(goal[0]), float(goal[1])
        if not (math.isfinite(gx) and math.isfinite(gy)):
            return None, f'goal ({gx}, {gy}) is not finite', warnings, 0
        if not (x_min <= gx <= x_max and y_min <= gy <= y_max):
            return None, (f'goal ({gx:.1f}, {gy:.1f}) is outside the planning bounds '
                          f'{list(b.bounds)}'), warnings, 0

        if static is None:
            obstacles = b.static_obstacles if self.use_scenario_obstacles else np.zeros((0, 3))
        else:
            obstacles = np.asarray(static, dtype=np.float64).reshape(-1, 3)
            why = check_static(obstacles)
            if why is not None:  # fail closed (usv_planner.inputs): refused whole
                return None, f'static obstacles refused: {why}', warnings, 0
        if tracks is not None:
            why = check_tracks(np.asarray(tracks, dtype=np.float64).reshape(-1, len(Track)))
            if why is not None:
                return None, f'tracks refused: {why}', warnings, 0
        sd = b.ship_domain.usv_safety_distance
        for i, (ox, oy, r) in enumerate(obstacles):
            if math.hypot(gx - ox, gy - oy) <= r + sd:
                return None, (f'goal ({gx:.1f}, {gy:.1f}) is inside static obstacle {i} at '
                              f'({ox:.1f}, {oy:.1f}) radius {r:.1f} m (+ safety distance '
                              f'{sd:g} m)'), warnings, 0

        vessels, dropped = self._vessels(tracks, now_s, tracks_stamp_s)
        scenario = replace(b, start=(x, y, yaw, speed), goal=(gx, gy),
                           static_obstacles=np.ascontiguousarray(obstacles), vessels=vessels)
        if check_start:
            conflict = escape.start_conflict(scenario)
            if conflict:
                return None, conflict, warnings, dropped
        return scenario, None, warnings, dropped

    def _planned_scenario(self, state, tracks, static, goal, now_s: float,
                          tracks_stamp_s: float | None, roles=None) -> _Planned:
        """The scenario a replan plans on (:class:`_Planned`). Outside the bounds the plan
        starts at the grid point inside, with the vessels predicted for when the USV gets
        there; escape margins replace what blocks the start (the note says which)."""
        outside = None
        if self.escape_scale > 0:
            state, outside = escape.into_bounds(state, self.base.bounds,
                                                self.base.grid_resolution)
        scenario, error, warnings, dropped = self.scenario_for(
            state, tracks, static, goal, now_s=now_s, tracks_stamp_s=tracks_stamp_s,
            check_start=False)
        if scenario is None:
            return _Planned(None, error, warnings, dropped, None, None, None, float(now_s))
        lead_in = None
        start_s = float(now_s)
        if outside is not None:
            scenario, lead_in, start_s, warning = escape.lead_in(scenario, outside, now_s)
            warnings.append(warning)
        inputs = scenario
        scenario = self.planning_view(scenario, roles)
        scenario, note = escape.escape_for(scenario, self.escape_scale)
        return _Planned(scenario, None, warnings, dropped, lead_in, note, inputs, start_s)

    def seeded(self, memory: Memory, rows: np.ndarray) -> Memory:
        """``memory`` with grid rows ``(t [s] absolute, x, y, heading, speed)`` (a plan in
        force) as the seed path of the next replans instead of the last optimizer result.
        The seed is a chain of grid steps: rows before a leg longer than one step (a flight's
        straight lead-out from the USV, ``usv_planner.flight._lead_out``) are left out."""
        rows = np.asarray(rows, dtype=np.float64)
        grid = Grid.of(self.base)
        ix, iy = grid.cells_of(rows[:, 1], rows[:, 2])
        jumps = np.flatnonzero(np.hypot(np.diff(ix), np.diff(iy)) > _LONGEST_STEP_CELLS)
        if jumps.size:
            first = int(jumps[-1]) + 1
            rows, ix, iy = rows[first:], ix[first:], iy[first:]
        dirs = np.array([nearest_direction(h) for h in rows[:, 3]], dtype=np.int64)
        modes = nearest_mode(SPEED_MODES, rows[:, 4])
        return replace(memory, steps=Steps(ix * grid.ny + iy, dirs, modes),
                       times=rows[:, 0].copy())

    def planning_view(self, scenario: Scenario, roles=None) -> Scenario:
        """``scenario`` as the optimizer sees it: the safety distance grown by ``margin_m``,
        and the COLREG roles ``roles`` (:class:`usv_planner.colregs.Roles`, or None): each
        vessel with its role, the planner's pseudo-vessels (port guards) added, and a
        stand-on's speed hold (:meth:`usv_planner.colregs.Roles.apply`)."""
        if roles is not None:  # roles, pseudo-vessels, a stand-on's speed hold
            scenario = roles.apply(scenario)
        if self.margin_m <= 0 and self.time_margin_s <= 0:
            return scenario
        d = scenario.ship_domain
        return replace(scenario, ship_domain=replace(
            d, usv_safety_distance=d.usv_safety_distance + self.margin_m,
            time_margin_s=d.time_margin_s + self.time_margin_s))

    def evaluate(self, scenario: Scenario, rows: np.ndarray) -> tuple[float, bool]:
        """(objective, feasible) of grid rows on the planning ``scenario`` (a result's
        ``scenario``): rows from its start, times taken from the steps themselves."""
        rows = np.asarray(rows, dtype=np.float64)
        if len(rows) < 2:
            return _NAN, False
        try:
            problem = build_problem(scenario, energy=self._energy)
        except (ScenarioError, PlanningError):
            return _NAN, False
        cost, _ = evaluate_steps(problem, rows_to_steps(problem, rows))
        return float(cost[C_OF]), bool(cost[C_FEASIBLE] > 0)

    def problem_for(self, state, tracks, static, goal, *, now_s: float = 0.0,
                    tracks_stamp_s: float | None = None, roles=None) -> Problem:
        """The :class:`Problem` a replan with these inputs plans on (for re-scoring paths),
        escape margins and a start moved inside the bounds included.

        Raises ReplannerError with the reason when the inputs cannot be planned on.
        """
        planned = self._planned_scenario(state, tracks, static, goal, now_s, tracks_stamp_s,
                                         roles)
        scenario = planned.scenario
        if scenario is None:
            raise ReplannerError(planned.error)
        conflict = escape.start_conflict(scenario)
        if conflict:
            raise ReplannerError(conflict)
        try:
            return build_problem(scenario, energy=self._energy)
        except (ScenarioError, PlanningError) as exc:
            raise ReplannerError(str(exc)) from None

    def score(self, problem: Problem, rows: np.ndarray) -> float:
        """Objective (eq. 17 + 20) of an ABSOLUTE- or relative-time path on ``problem``; a
        lead-in row from outside the planning bounds is left out."""
        rows = np.asarray(rows, dtype=np.float64)
        x_min, x_max, y_min, y_max = problem.scenario.bounds
        if len(rows) and not (x_min <= rows[0, 1] <= x_max and y_min <= rows[0, 2] <= y_max):
            rows = rows[1:]
        if len(rows) < 2:
            return _NAN
        cost, _ = evaluate_steps(problem, rows_to_steps(problem, rows))
        return float(cost[C_OF])

    def plan(self, now_s: float, state, tracks=None, static=None, goal=None, *,
             tracks_stamp_s: float | None = None, index: int = 0, roles=None,
             memory: Memory | None = None, effort: int = 1) -> ReplanResult:
        """Plan from ``state`` at sim time ``now_s`` [s]; the next call's warm start is
        ``result.memory``.

        Args:
            now_s: time of ``state`` [s]; the path's ``t`` column is ``now_s`` + planned time.
            state: ``[x, y, yaw, u, v, r]`` (``odom_to_array``); NaN -> error.
            tracks: ``(n, 7)`` ``[x, y, vx, vy, length, beam, id]`` or None; a set with a
                bad row (:func:`usv_planner.inputs.check_tracks`) is refused whole (error).
            static: ``(n, 3)`` ``[x, y, radius]``, or None for the scenario's obstacles.
            goal: ``(x, y)`` [m] or None (-> error).
            tracks_stamp_s: time of the tracks [s] (default ``now_s``); vessels are moved
                at constant velocity to ``now_s``.
            index: replan number used for the seed (``seed + index``).
            roles: the COLREG roles (:class:`usv_planner.colregs.Roles`) for the planning
                domains; None = the paper's symmetric domains.
            memory: the previous replan's ``result.memory`` (None: a cold start).
            effort: the optimizer runs ``effort`` x its iterations (or its time budget).
        """
        effort = int(effort)
        if effort < 1:
            raise ReplannerError(f'effort = {effort!r}: must be an integer >= 1')
        k = int(index)
        memory = Memory() if memory is None else memory
        seed = self.seed + k
        base = dict(index=k, now_s=float(now_s), seed=seed, algorithm=self.algorithm,
                    iterations=0)
        if not math.isfinite(now_s):
            return ReplanResult(**base, path=np.zeros((0, 5)), feasible=False,
                                error=f'replan time {now_s!r} is not finite', memory=memory)
        p = self._planned_scenario(state, tracks, static, goal, now_s, tracks_stamp_s, roles)
        n_tracks = 0 if tracks is None else len(np.asarray(tracks).reshape(-1, len(Track)))
        warnings = p.warnings + ([p.note] if p.note else [])
        common = dict(warnings=tuple(warnings), n_tracks=n_tracks, n_dropped_tracks=p.dropped)
        if p.scenario is None:
            return ReplanResult(**base, path=np.zeros((0, 5)), feasible=False, error=p.error,
                                memory=memory, **common)
        result = self._plan_on(p.scenario, base, common, p.start_s, memory, effort)
        fell_back = False
        if not result.ok and result.scenario is not None and p.scenario.vessels:
            result, fell_back = self._least_risk(result, p.scenario, base, common, p.start_s,
                                                 effort)
        if p.lead_in is not None and result.ok:
            result = replace(result, path=np.vstack([p.lead_in, result.path]))
        fallback = (LEAST_RISK if fell_back else
                    ESCAPE if p.note is not None or p.lead_in is not None else NO_FALLBACK)
        return replace(result, escape=fallback != NO_FALLBACK, fallback=fallback,
                       inputs_scenario=p.inputs, start_s=p.start_s)

    def _least_risk(self, failed: ReplanResult, scenario: Scenario, base: dict, common: dict,
                    start_s: float, effort: int = 1) -> tuple[ReplanResult, bool]:
        """When no path keeps out of the ship domains, the path that keeps out of smaller
        ones: the domains' t_sample, r_min and dislimit times ``escape_scale``, then its
        square (the planning margin -- half the hull plus the tracking allowance -- stays, so
        the hulls keep apart). A plan, even one through the full domains, beats flying a plan
        in force that no longer fits (or none). Returns (result, whether it fell back)."""
        if self.escape_scale <= 0:
            return failed, False
        for scale in (self.escape_scale, self.escape_scale ** 2):
            smaller = escape.escape_scenario(scenario, scale, static=False, vessels=True)
            note = (f'least-risk plan ({failed.error}; planned with the ship domains at '
                    f'{scale:g} of t_sample/r_min/dislimit)')
            result = self._plan_on(smaller, base, {**common, 'warnings': (*common['warnings'],
                                                                           note)}, start_s,
                                   failed.memory, effort)
            if result.ok:
                return result, True
            failed = replace(failed, memory=result.memory)
        return failed, False

    def _plan_on(self, scenario: Scenario, base: dict, common: dict, now_s: float,
                 memory: Memory, effort: int = 1) -> ReplanResult:
        """One optimizer run on the per-replan ``scenario``, warm-started from ``memory``;
        the result's ``memory`` is what it leaves for the next run."""
        conflict = escape.start_conflict(scenario)
        if conflict:
            return ReplanResult(**base, path=np.zeros((0, 5)), feasible=False, error=conflict,
                                scenario=scenario, memory=memory, **common)
        try:
            problem = build_problem(scenario, energy=self._energy)
        except (ScenarioError, PlanningError) as exc:
            return ReplanResult(**base, path=np.zeros((0, 5)), feasible=False,
                                error=str(exc), scenario=scenario, memory=memory, **common)

        warm, warm_path, warm_ok, memory = self._warm_start(problem, scenario, now_s, memory)
        t0 = time.perf_counter()
        result, iters = self._run(problem, base['seed'], warm, effort)
        runtime = time.perf_counter() - t0
        if result.warm is not None:
            memory = replace(memory, tau=result.warm.tau, tau_v=result.warm.tau_v)
        memory = replace(memory, key=self._key(scenario))
        if not result.feasible:
            return ReplanResult(
                **{**base, 'iterations': iters}, path=np.zeros((0, 5)), feasible=False,
                runtime_s=runtime, error=self._why_infeasible(problem, iters),
                warm_path=warm_path, warm_path_feasible=warm_ok, scenario=scenario,
                memory=memory, **common)
        path = result.path.copy()
        path[:, 0] += now_s
        memory = replace(memory, steps=result.steps, times=path[:, 0].copy())
        return ReplanResult(
            **{**base, 'iterations': iters}, path=path, feasible=True,
            objective=result.objective, terms=result.terms(), runtime_s=runtime,
            warm_path=warm_path, warm_path_feasible=warm_ok, scenario=scenario,
            memory=memory, **common)

    # --- internals --------------------------------------------------------------------

    @classmethod
    def _why_infeasible(cls, problem: Problem, iters: int) -> str:
        x, y = problem.node_xy(int(problem.ip[I_START]))
        inside = escape.red_vessels(problem.scenario, float(x), float(y))
        if inside:
            return (f'no feasible path: the USV\'s grid point ({float(x):.0f}, {float(y):.0f}) '
                    f'is inside the ship domain (red zone) of vessel '
                    f'{", ".join(map(str, inside))}')
        return f'no feasible path found in {iters} iterations'

    @staticmethod
    def _key(scenario: Scenario) -> bytes:
        return np.concatenate([np.asarray(scenario.bounds, dtype=np.float64),
                               [scenario.grid_resolution, *scenario.goal],
                               np.asarray(scenario.static_obstacles).ravel()]).tobytes()

    def _vessels(self, tracks, now_s: float, stamp_s: float | None) -> tuple[tuple, int]:
        if tracks is None:
            return (), 0
        arr = np.asarray(tracks, dtype=np.float64)
        if arr.size == 0:
            return (), 0
        arr = arr.reshape(-1, len(Track))  # checked whole by scenario_for (usv_planner.inputs)
        dt = 0.0 if stamp_s is None else float(now_s) - float(stamp_s)
        vessels = []
        for x, y, vx, vy, length, beam, vid in arr:
            vessels.append(Vessel(id=int(vid), x=float(x + vx * dt), y=float(y + vy * dt),
                                  heading=float(math.atan2(vy, vx)),
                                  speed=float(math.hypot(vx, vy)), length=float(length),
                                  beam=float(beam)))
        return tuple(vessels), 0

    def _warm_start(self, problem: Problem, scenario: Scenario, now_s: float, memory: Memory
                    ) -> tuple[WarmStart | None, bool, bool, Memory]:
        """(warm start, seed path offered, seed path feasible, memory): a new problem key
        drops the pheromone and the seed path."""
        if memory.tau is None or memory.key != self._key(scenario) \
                or memory.tau.shape != (problem.nx * problem.ny,):
            return None, False, False, replace(memory, steps=None, times=None)
        warm = WarmStart(memory.tau, memory.tau_v)
        steps = memory.steps
        if steps is None:
            return warm, False, False, memory
        start = int(problem.ip[I_START])
        hits = np.flatnonzero(steps.node == start)
        if hits.size == 0:
            return warm, False, False, memory
        i = int(hits[np.argmin(np.abs(memory.times[hits] - now_s))])
        if i >= steps.n:
            return warm, False, False, memory
        sx, sy, sh, sv = scenario.start
        node = steps.node[i:].copy()
        dirs = steps.dirs[i:].copy()
        modes = steps.modes[i:].copy()
        dirs[0] = nearest_direction(sh)
        modes[0] = nearest_mode(SPEED_MODES, sv)
        suffix = Steps(node, dirs, modes)
        if suffix.n > problem.max_steps:
            return warm, False, False, memory
        warm.steps = suffix
        cost, _ = evaluate_steps(problem, suffix)
        return warm, True, bool(cost[C_FEASIBLE] > 0), memory

    def _run(self, problem: Problem, seed: int, warm: WarmStart | None,
             effort: int = 1) -> tuple[PlanResult, int]:
        if self.time_budget_s <= 0:
            iters = self.iterations * effort
            r = plan(problem, self.algorithm, iterations=iters, seed=seed,
                     backend=self.backend, warm=warm)
            return r, iters
        # Wall-clock budget: chunks chained by warm start until the budget is spent.
        deadline = time.perf_counter() + self.time_budget_s * effort
        chunk, total, j = 5, 0, 0
        best: PlanResult | None = None
        while True:
            t0 = time.perf_counter()
            r = plan(problem, self.algorithm, iterations=chunk, seed=seed * 1_000_003 + j,
                     backend=self.backend, warm=warm)
            total += chunk
            j += 1
            if best is None or (r.feasible and not (best.feasible and
                                                    best.objective <= r.objective)):
                best = r
            if r.warm is not None:
                warm = WarmStart(r.warm.tau, r.warm.tau_v, r.warm.steps or
                                 (warm.steps if warm is not None else None))
            per_iter = (time.perf_counter() - t0) / chunk
            left = deadline - time.perf_counter()
            if left <= per_iter or r.algorithm == 'pso' and left <= 0:
                break
            chunk = max(1, min(10 * chunk, int(0.5 * left / max(per_iter, 1e-6))))
        assert best is not None
        return best, total


def path_heading_ok(path: np.ndarray) -> bool:
    """True when consecutive headings of ``path`` rows obey the 16-grid turn limit."""
    dirs = [nearest_direction(h) for h in np.asarray(path)[:, 3]]
    return all(are_neighbours(a, b) for a, b in zip(dirs, dirs[1:]))
