"""A ROS-free simulation of one scenario: CyberShip II following a plan among vessel traffic.

Composes :class:`usv_sim.cybership2.CyberShip2` (dynamics, actuators, drive energy),
:class:`usv_sim.guidance.LOSGuidance` (path following), :class:`usv_sim.traffic.Traffic`
(the other vessels) and :class:`usv_sim.encounter.EncounterLog` (scoring). The simulator
node wraps this class; it holds no ROS types. Frames: ENU ``map`` [m], yaw [rad] CCW from +x.
"""

from __future__ import annotations

import math

import numpy as np

from . import _advance as _adv
from .cybership2 import _T as _TIME, ActuatorCommand, CyberShip2, _run_const
from .colregs_judge import ColregJudge, count_violations
from .encounter import EncounterLog
from .energy import steady_propeller_speed, top_speed
from .guidance import BRAKE_SPEED, GuidanceGains, LOSGuidance
from usv_interfaces_py.tracks import tracks_from_states
from usv_interfaces_py.vessel import VesselParams
from .traffic import Traffic

__all__ = ['Simulation', 'PlanError', 'validate_plan', 'default_goal_tolerance']


_NO_COMMAND = ActuatorCommand()  # frozen: one instance serves every hold
_HALF_PI = 0.5 * math.pi


def _pose_velocity(state: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """(x, y, yaw, u, v, r) of a CyberShip II state as floats: ``CyberShip2.eta`` and
    ``.nu`` without their arrays (the same numbers; the per-step path)."""
    n, e, psi, u, v, r = state[:6].tolist()
    a = _HALF_PI - psi
    return e, n, math.atan2(math.sin(a), math.cos(a)), u, -v, -r


def _ship_step(ship: CyberShip2, dt: float, command: ActuatorCommand, buf: np.ndarray) -> None:
    """``ship.step(dt, command)``: without a log, the dynamics kernel called directly after
    ``CyberShip2.run``'s checks done on plain floats (it costs several times the step)."""
    if ship._log_on or type(command) is not ActuatorCommand:
        ship.step(dt, command)
        return
    vals = (command.n_port, command.n_stbd, command.delta_port, command.delta_stbd,
            command.n_bow)
    isfinite = math.isfinite
    if not (isfinite(vals[0]) and isfinite(vals[1]) and isfinite(vals[2])
            and isfinite(vals[3]) and isfinite(vals[4])):
        ship.step(dt, command)  # raises, naming the command
        return
    buf[0], buf[1], buf[2], buf[3], buf[4] = vals
    _run_const(ship.coeffs, ship.state, buf, dt, 1)


class _Block:
    """The arrays of :func:`usv_sim._advance.advance_block` for one :class:`Traffic`: its
    vessels' routes (``_Route``'s lists, padded), the row and sample buffers, and the
    guidance's constants and feedforward table (rebuilt when the guidance or its plan is
    another object)."""

    SAMPLES = 64  # COLREG samples per kernel call (at 1 Hz, 64 s of steps)

    def __init__(self, traffic: Traffic):
        self.traffic = traffic
        routes = traffic._routes
        nv = len(routes)
        m = max([len(r._pts) for r in routes], default=1)
        self.R = np.zeros((nv, _adv.N_R))
        self.pts = np.zeros((nv, m, 2))
        self.cum = np.zeros((nv, m))
        self.seg_len = np.ones((nv, max(m - 1, 1)))
        self.headings = np.zeros((nv, max(m - 1, 1)))
        self.n_pts = np.zeros(nv, dtype=np.int64)
        for i, (v, r) in enumerate(zip(traffic.vessels, routes)):
            self.R[i] = (v.id, v.speed, v.length, v.beam, r.heading0, *r._last_dir)
            k = len(r._pts)
            self.n_pts[i] = k
            self.pts[i, :k] = r._pts
            self.cum[i, :k] = r._cum
            self.seg_len[i, :k - 1] = r._seg_len
            self.headings[i, :k - 1] = r._headings
        self.rows = np.zeros((nv, 9))
        self.samples = np.zeros((self.SAMPLES, 6))
        self.sample_rows = np.zeros((self.SAMPLES, nv, 9))
        self.colreg = np.zeros(2)
        self.out = np.zeros(_adv.N_O)
        self.GS = np.zeros(_adv.N_GS)
        self._g: LOSGuidance | None = None
        self._G = np.zeros(_adv.N_G)
        self._ff_rows: np.ndarray | None = None
        self._ff = np.zeros(0)
        self._plan = np.zeros((0, 5))

    def guidance_constants(self, g: LOSGuidance) -> np.ndarray:
        """``G``: the products LOSGuidance forms from its gains on every call (the same)."""
        if g is not self._g:
            gains = g.gains
            G = self._G
            G[_adv.G_ACCEPT] = gains.accept_m * g._len
            G[_adv.G_LOOKAHEAD] = gains.lookahead_m * g._len
            G[_adv.G_CAP] = g._max_intercept
            G[_adv.G_RATE_FF] = gains.rate_feedforward
            G[_adv.G_KP] = gains.kp
            G[_adv.G_TI] = gains.ti * g._tim
            G[_adv.G_TD] = gains.td * g._tim
            G[_adv.G_TU] = gains.tu * g._tim
            G[_adv.G_KU] = gains.ku / g._len
            G[_adv.G_RUDDER_SPEED] = g._rudder_speed
            G[_adv.G_DELTA_MAX] = g._delta_max
            G[_adv.G_N_MAX] = g._n_max
            G[_adv.G_N_MIN] = g._n_min
            G[_adv.G_BRAKE] = BRAKE_SPEED * g._tim
            self._g = g
            self._ff_rows = None
        return self._G

    def plan(self, g: LOSGuidance) -> tuple[np.ndarray, np.ndarray]:
        """The guidance's rows as the kernel takes them, and per row (segment) the propeller
        feedforward of its u_ref (NaN: not asked for yet; ``LOSGuidance._feedforward`` gives
        the same number for a u_ref once it has been asked, so the table is kept while the
        rows are the same object)."""
        if self._ff_rows is not g.rows:
            self._ff_rows = g.rows
            self._ff = np.full(len(g.rows), np.nan)
            self._plan = np.ascontiguousarray(g.rows, dtype=np.float64).reshape(-1, 5)
        return self._plan, self._ff


class PlanError(ValueError):
    """A plan was refused; the message says what is wrong (the last good plan is kept)."""


#: a plan may leave the map by this many USV lengths (an escape from just outside it)
PLAN_OFF_MAP_LENGTHS = 2.0
#: a plan may ask for this much more than the top speed (stamps are rounded to 1 ns)
PLAN_SPEED_SLACK = 1.05


def default_goal_tolerance(params: VesselParams) -> float:
    """Distance [m] from the goal at which a run counts as arrived: one USV length at its
    scale (SPEC §7), 87.9 m for CyberShip II at 1:70 (Fossen 2011 suggests a circle of
    acceptance of 2 L; the planner's path ends at the goal itself, so one L is asked)."""
    return params.length * params.scale_lambda


def validate_plan(rows) -> np.ndarray:
    """Check plan rows (t [s], x [m], y [m], heading [rad], speed [m/s]) -> (k, 5) float array.

    Raises:
        PlanError: not a (k, 5) array, empty, NaN/inf, or stamps going back in time.
    """
    try:
        a = np.array(rows, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise PlanError(f'plan is not numeric rows (t, x, y, heading, speed): {exc}') from None
    if a.size == 0:
        raise PlanError('plan is empty: need at least one row (t, x, y, heading, speed)')
    if a.ndim != 2 or a.shape[1] != 5:
        raise PlanError(f'plan has shape {a.shape}: need (k, 5) rows of t, x, y, heading, '
                        'speed')
    bad = ~np.isfinite(a)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        col = ('t', 'x', 'y', 'heading', 'speed')[j]
        raise PlanError(f'plan row {i} {col} = {a[i, j]!r}: must be finite')
    back = np.nonzero(np.diff(a[:, 0]) < 0)[0]
    if len(back):
        i = int(back[0]) + 1
        raise PlanError(f'plan row {i} t = {a[i, 0]!r} s is before row {i - 1} t = '
                        f'{a[i - 1, 0]!r} s: stamps must not go back in time')
    return a


class Simulation:
    """One scenario at full scale: ``step()`` advances ``dt`` [s] (default 0.05 s).

    Args:
        scenario: a ``usv_interfaces_py.scenario.Scenario`` (start, goal, obstacles, vessels,
            ship domain).
        params: the vessel parameters (one source of truth with the planner's energy).
        dt: step [s]. rng: seeded Generator for tracker noise (sigma_pos [m],
            sigma_vel [m/s]). goal_tolerance_m: default :func:`default_goal_tolerance`.
    """

    def __init__(self, scenario, params: VesselParams, *, dt: float = 0.05,
                 rng: np.random.Generator | None = None, sigma_pos: float = 0.0,
                 sigma_vel: float = 0.0, goal_tolerance_m: float | None = None,
                 gains: GuidanceGains = GuidanceGains(), log_capacity: int = 0):
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f'dt = {dt!r}: must be a finite number > 0 [s]')
        self.scenario = scenario
        self.params = params
        self.top_speed = top_speed(params)  # [m/s] at the scenario's scale
        self.dt = float(dt)
        x, y, yaw, u0 = scenario.start
        self.ship = CyberShip2(params, eta=(x, y, yaw), nu=(u0, 0.0, 0.0),
                               log_capacity=log_capacity)
        n0 = steady_propeller_speed(params, u0)
        self.ship.set_state((x, y, yaw), (u0, 0.0, 0.0), (n0, n0, 0.0, 0.0, 0.0))
        self.guidance = LOSGuidance(params, gains=gains)
        self.traffic = Traffic(scenario.vessels, sigma_pos=sigma_pos, sigma_vel=sigma_vel,
                               rng=rng, islands=scenario.static_obstacles)
        tol = (default_goal_tolerance(params) if goal_tolerance_m is None
               else float(goal_tolerance_m))
        self.encounters = EncounterLog(domain=scenario.ship_domain,
                                       static_obstacles=scenario.static_obstacles,
                                       goal=scenario.goal, vessel_ids=self.traffic.ids,
                                       goal_tolerance_m=tol, start_xy=(x, y), start_yaw=yaw,
                                       usv_length=params.length * params.scale_lambda,
                                       usv_beam=params.beam * params.scale_lambda)
        self.colregs = ColregJudge(params.length * params.scale_lambda,
                                   params.beam * params.scale_lambda)
        self.plan: np.ndarray | None = None
        self.command = ActuatorCommand()
        self._cmd = np.zeros(5)  # the command as the dynamics kernel takes it
        self._block: _Block | None = None  # advance()'s compiled loop's arrays

    # -- plan -------------------------------------------------------------------------------
    def set_plan(self, rows) -> None:
        """Follow a new plan (rows t, x, y, heading, speed; t in simulation time [s]).

        Raises:
            PlanError: the plan is refused; the previous plan stays in force.
        """
        plan = validate_plan(rows)
        self.check_flyable(plan)
        self.plan = plan
        self.guidance.set_path(plan, position=tuple(self.pose[:2]), t=self.time)

    def check_flyable(self, plan: np.ndarray, *, stamp_s: float | None = None,
                      max_age_s: float = math.inf) -> None:
        """Refuse validated plan rows this ship cannot fly from now on.

        Raises:
            PlanError: a pose more than :data:`PLAN_OFF_MAP_LENGTHS` USV lengths outside the
                scenario bounds; a speed (row ``speed`` column) beyond
                :data:`PLAN_SPEED_SLACK` x the top speed; the plan's ``stamp_s`` (when given,
                > 0) or its last pose more than ``max_age_s`` before the sim time.
        """
        x0, x1, y0, y1 = self.scenario.bounds
        slack = PLAN_OFF_MAP_LENGTHS * self.params.length * self.params.scale_lambda
        x, y = plan[:, 1], plan[:, 2]
        out = np.maximum.reduce([x0 - x, x - x1, y0 - y, y - y1])
        far = np.nonzero(out > slack)[0]
        if len(far):
            i = int(far[0])
            raise PlanError(f'plan pose {i} ({x[i]:.6g}, {y[i]:.6g}) m is {out[i]:.6g} m off the '
                            f'map {[x0, x1, y0, y1]} (limit {slack:.0f} m)')
        vmax = PLAN_SPEED_SLACK * self.top_speed
        fast = np.nonzero(plan[:, 4] > vmax)[0]
        if len(fast):
            i = int(fast[0])
            raise PlanError(f'plan pose {i} asks for {plan[i, 4]:.6g} m/s: beyond the top speed '
                            f'{self.top_speed:.2f} m/s')
        now = self.time
        if stamp_s is not None and stamp_s > 0 and stamp_s < now - max_age_s:
            raise PlanError(f'plan stamped {stamp_s:.3f} s, {now - stamp_s:.3f} s before the sim '
                            f'time {now:.3f} s (limit {max_age_s:g} s)')
        if plan[-1, 0] < now - max_age_s:
            raise PlanError(f'plan ends at {plan[-1, 0]:.3f} s, {now - plan[-1, 0]:.3f} s before '
                            f'the sim time {now:.3f} s (limit {max_age_s:g} s)')

    # -- state ------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return self.ship.time

    @property
    def pose(self) -> np.ndarray:
        """(x [m], y [m], yaw [rad]) in ``map`` (ENU)."""
        return self.ship.eta

    @property
    def body_velocity(self) -> np.ndarray:
        """(u forward [m/s], v left [m/s], r CCW [rad/s])."""
        return self.ship.nu

    @property
    def power_W(self) -> float:
        """Electrical power now [W] (both motors + payload)."""
        return self.ship.power_W

    @property
    def energy_J(self) -> float:
        """Electrical energy used since start [J]."""
        return float(self.ship.state[11])

    def vessels(self) -> np.ndarray:
        """True vessel states now, rows (id, x, y, vx, vy, heading, speed, length, beam)."""
        return self.traffic.states(self.time)

    def tracks(self) -> np.ndarray:
        """Tracked vessels now (with the configured noise), same columns as vessels()."""
        return self.traffic.tracks(self.time)

    def planner_tracks(self) -> np.ndarray:
        """:meth:`tracks` in the columns of ``/obstacles/tracks`` and the planner:
        ``(n, 7)`` ``[x, y, vx, vy, length, beam, id]``."""
        return tracks_from_states(self.tracks())

    # -- stepping ---------------------------------------------------------------------------
    def step(self) -> None:
        """Advance one dt: guidance (or hold still with no plan), dynamics, traffic, judging."""
        ship, dt = self.ship, self.dt
        x, y, yaw, u, v, r = _pose_velocity(ship.state)
        # with no plan (or past its end) the guidance asks for zero speed: the USV holds still
        self.command = self.guidance.command(ship.time, (x, y, yaw), (u, v, r), dt)
        _ship_step(ship, dt, self.command, self._cmd)  # dynamics
        self._account()

    def hold(self) -> None:
        """Advance one dt with the USV frozen in its state (pose, velocity, actuators): time
        passes and the traffic moves, no energy is used; accounting runs. For waiting for the
        first plan at the start pose."""
        self.ship.state[_TIME] += self.dt
        self.command = _NO_COMMAND
        self._account()

    def _account(self) -> None:
        """After the USV's step: the traffic at the new time, then the judging."""
        ship = self.ship
        t = ship.time
        x, y, yaw, u, v, _ = _pose_velocity(ship.state)
        self.traffic.advance(t, (x, y, yaw), (u, v))  # colregs vessels react (others: no-op)
        vessels = self.traffic.states(t)
        self.encounters.update(self.dt, t, x, y, yaw, math.hypot(u, v), vessels,
                               float(ship.state[11]))
        judge = self.colregs
        if t >= judge.next_s:  # COLREG judging samples at 1 Hz
            c, s = math.cos(yaw), math.sin(yaw)
            judge.update(t, x, y, yaw, u * c - v * s, u * s + v * c, vessels)

    def advance(self, n_steps: int, *, hold: bool = False, stop_at_goal: bool = True) -> int:
        """Up to ``n_steps`` :meth:`step` s (:meth:`hold` s with ``hold``) in one call, e.g.
        the steps between two publish times; stops after the step that reaches the goal
        when ``stop_at_goal``. Returns the number of steps done.

        With passive traffic (no ``colregs`` vessel), the shipped guidance and no dynamics
        log, the steps run in one compiled loop (:func:`usv_sim._advance.advance_block`)
        with the same arithmetic as :meth:`step`, so every state and figure is bit-identical
        to calling :meth:`step` (:meth:`hold`) ``n_steps`` times; otherwise they are those
        calls."""
        n = int(n_steps)
        if n > 0 and self._compiled_ok():
            return self._advance_compiled(n, hold, stop_at_goal)
        one = self.hold if hold else self.step
        enc = self.encounters
        for k in range(n):
            one()
            if stop_at_goal and enc.reached_goal:
                return k + 1
        return max(0, n)

    def _compiled_ok(self) -> bool:
        """Whether :meth:`advance` may run compiled: the pieces are the shipped classes (not
        subclasses, not replaced) and nothing the kernel does not do is asked for."""
        cls = type(self)
        return (type(self.traffic) is Traffic and not self.traffic.reactive
                and type(self.guidance) is LOSGuidance and type(self.ship) is CyberShip2
                and not self.ship._log_on and type(self.encounters) is EncounterLog
                and type(self.colregs) is ColregJudge
                and (cls is Simulation or (cls.step is Simulation.step
                                           and cls.hold is Simulation.hold
                                           and cls._account is Simulation._account)))

    def _advance_compiled(self, n: int, hold: bool, stop_at_goal: bool) -> int:
        """:meth:`advance` in compiled blocks, back in Python only for what the kernel
        leaves to it (``usv_sim._advance``'s module docstring)."""
        ship, g, enc, judge = self.ship, self.guidance, self.encounters, self.colregs
        blk = self._block
        if blk is None or blk.traffic is not self.traffic:
            blk = self._block = _Block(self.traffic)
        G = blk.guidance_constants(g)
        plan, ff = blk.plan(g)
        GS = blk.GS
        GS[_adv.GS_SEGMENT] = g.segment
        GS[_adv.GS_XTE] = g.cross_track_error
        GS[_adv.GS_U_REF] = g.u_ref
        GS[_adv.GS_R_REF] = g.r_ref
        GS[_adv.GS_HAS_PSI_REF] = g.psi_ref is not None
        GS[_adv.GS_PSI_REF] = 0.0 if g.psi_ref is None else g.psi_ref
        GS[_adv.GS_I_PSI] = g._i_psi
        GS[_adv.GS_I_U] = g._i_u
        colreg = blk.colreg
        rows, out = blk.rows, blk.out
        total = 0
        try:
            while total < n:
                colreg[0], colreg[1] = judge.next_s, judge.sample_s
                done, status, n_samples = _adv.advance_block(
                    n - total, hold, stop_at_goal, self.dt, ship.coeffs, ship.state, plan, G,
                    GS, ff, blk.R, blk.pts, blk.cum, blk.seg_len, blk.headings, blk.n_pts,
                    rows, enc._ids, enc._S, enc._V, enc.static, enc._I, enc._P, enc._vflags,
                    enc._iflags, colreg, blk.samples, blk.sample_rows, out)
                total += done
                if done:
                    self.command = _NO_COMMAND if hold else ActuatorCommand(
                        *out[_adv.O_CMD:_adv.O_CMD + 5].tolist())
                for k in range(n_samples):
                    t, x, y, yaw, vx, vy = blk.samples[k].tolist()
                    judge.update(t, x, y, yaw, vx, vy, blk.sample_rows[k])
                if status == _adv.ST_DONE:
                    break
                if status == _adv.ST_EVENTS:
                    t, x, y = out[_adv.O_T:_adv.O_Y + 1].tolist()
                    enc._record_events(t, x, y, rows)
                    if stop_at_goal and enc.reached_goal:
                        break
                elif status == _adv.ST_NEED_FF:
                    ff[int(GS[_adv.GS_SEGMENT])] = g._feedforward(float(out[_adv.O_U_REF]))
                elif status == _adv.ST_BAD_COMMAND:
                    self._sync_guidance(GS)
                    self.command = ActuatorCommand(*out[_adv.O_CMD:_adv.O_CMD + 5].tolist())
                    _ship_step(ship, self.dt, self.command, self._cmd)  # raises, naming it
                    self._account()
                    total += 1
                    if stop_at_goal and enc.reached_goal:
                        break
                elif status == _adv.ST_BAD_ID:
                    known = set(enc.ids)
                    raise KeyError(next(int(i) for i in rows[:, 0] if int(i) not in known))
        finally:
            if not hold:
                self._sync_guidance(GS)
        return total

    def _sync_guidance(self, GS: np.ndarray) -> None:
        """The kernel's guidance state back into :attr:`guidance`."""
        g = self.guidance
        st = GS.tolist()
        g.segment = int(st[_adv.GS_SEGMENT])
        g.cross_track_error = st[_adv.GS_XTE]
        g.u_ref = st[_adv.GS_U_REF]
        g.r_ref = st[_adv.GS_R_REF]
        g.psi_ref = st[_adv.GS_PSI_REF] if st[_adv.GS_HAS_PSI_REF] else None
        g._i_psi = st[_adv.GS_I_PSI]
        g._i_u = st[_adv.GS_I_U]

    def run(self, duration_s: float, *, stop_at_goal: bool = True) -> None:
        """Step for ``duration_s`` [s], or until the goal is reached (:meth:`advance`)."""
        self.advance(int(round(duration_s / self.dt)), stop_at_goal=stop_at_goal)

    def summary(self) -> dict:
        """Run figures: reached_goal, travel_time_s, distance_m, energy_J, sum_PiCi,
        delta_teta, stop_time_s, red_zone_entries, static_contacts, min_distance_m, and the
        hull judging of :class:`usv_sim.encounter.EncounterLog` (collisions, groundings,
        margin_intrusions with their times, red_zone_time_s, cpa, events, safe), and the
        COLREG judging of :class:`usv_sim.colregs_judge.ColregJudge`: ``colregs`` (one entry
        per encounter) and ``colreg_violations`` (encounters with a hard violation)."""
        out = self.encounters.summary()
        enc = self.colregs.evaluate()
        out['colregs'] = enc
        out['colreg_violations'] = count_violations(enc)
        return out
