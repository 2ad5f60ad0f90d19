"""A planning problem: a scenario turned into the arrays the optimizers' kernels work on.

Built once per scenario (or per replan): the grid's static feasibility (eq. 11), the
heuristic eta (eq. 3), the packed vessel domains (eq. 12-15), the energy table of the speed
modes (eq. 4-9, from the vessel model in ``usv_sim``), and the objective's weights with the
normalisation S1, S2 (eq. 17).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from usv_interfaces_py.domain import pack_vessels
from usv_interfaces_py.grid import Grid, nearest_mode
from usv_interfaces_py.scenario import SPEED_MODES, Scenario, ScenarioError, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.energy import speed_mode_energy

from . import grid
from ._kernels import (F_ALPHA, F_ALPHA_LS, F_BETA0, F_BETA1, F_BETA_LS, F_BLUE2, F_EVAP,
                       F_GOAL_X, F_GOAL_Y, F_GREEN2, F_PSO_C1, F_PSO_C2, F_PSO_W, F_Q, F_RES,
                       F_STOP_DT, F_TAU0, F_TAU_MIN, F_XMAX, F_XMIN, F_YMAX, F_YMIN, I_MAX_STEPS,
                       I_MAX_STOPS, I_ELITIST, I_HEUR, I_NBEST, I_TURN_SPACING, I_NDEP, I_NQ,
                       I_NX, I_NY, I_POP, I_PSO_K, I_DEP_ROWS, I_LS_VESSELS, I_ESCAPE_OUT,
                       I_START, I_START_DIR, I_START_MODE, I_SUBSTEPS, N_FP, N_IP)
from ._kernels import viable_states
from .cost import normalisation


class PlanningError(RuntimeError):
    """The problem cannot be planned (e.g. the goal is unreachable among static obstacles)."""


def energy_table(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Steady power [W] of each speed mode and extra energy [J] of each speed change.

    Computed by ``usv_sim.energy`` from the same vessel-parameter file the simulator reads
    (SPEC §6: one source of truth).
    """
    params = load_vessel_params(vessel_params_path(scenario))
    power, accel = speed_mode_energy(params, SPEED_MODES)
    return np.asarray(power, dtype=np.float64), np.asarray(accel, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class StaticGrid:
    """What depends only on the workspace, the static obstacles and the goal (cached)."""

    nx: int
    ny: int
    px: np.ndarray  # node x [m]
    py: np.ndarray  # node y [m]
    free_node: np.ndarray
    free_edge: np.ndarray
    clear_d: np.ndarray  # clearance beyond the safety distance [m], D of eq. 21
    goal_mask: np.ndarray
    geo: np.ndarray  # geodesic distance to the goal region [m]
    offsets: np.ndarray  # flat index offset of each direction
    log_move: np.ndarray  # log eta of each move (node * 16 + dir), ``progress`` heuristic
    viable: np.ndarray  # (node * 16 + dir) states that can reach the goal (turn limit)
    sz_edge: np.ndarray  # islands' zone probability per second along each move (node * 16 + dir)
    sz_node: np.ndarray  # the same at each node (a stop)


_STATIC_CACHE: dict[bytes, StaticGrid] = {}


def _static_key(scenario: Scenario) -> bytes:
    opt = scenario.optimizer
    parts = np.concatenate([np.asarray(scenario.bounds, dtype=np.float64),
                            [scenario.grid_resolution, scenario.ship_domain.usv_safety_distance,
                             scenario.goal[0], scenario.goal[1], opt.goal_tolerance],
                            np.asarray(scenario.static_obstacles, dtype=np.float64).ravel(),
                            [opt.substeps, float(opt.island_zones), scenario.ship_domain.blue_scale,
                             scenario.ship_domain.green_scale, scenario.ship_domain.p_blue,
                             scenario.ship_domain.p_green]])
    return parts.tobytes()


def island_zone_rates(px, py, offsets, obstacles, sd: float, res: float, substeps: int,
                      blue_scale: float, green_scale: float, p_blue: float, p_green: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The islands' share of eq. 18 (#10 item 5): P_i per second along each move and at each
    node.

    An island of radius R has a blue ring out to R + blue_scale * SD and a green ring out to
    R + green_scale * SD beyond its red wall R + SD (which no free move enters), with the
    vessels' blue and green probabilities. A move is sampled where the kernels sample a
    vessel's zones (fractions k / substeps, k = 1..substeps), each sample standing for
    1 / substeps of the step's time; the islands' P is the largest ring met, not a sum.
    Only nodes within a knight move (sqrt(5) cells) of an island's rings are computed.
    """
    n = len(px)
    edge = np.zeros(n * 16)
    node = np.zeros(n)
    if len(obstacles) == 0 or (p_blue == 0.0 and p_green == 0.0):
        return edge, node
    reach = max(blue_scale, green_scale) * sd + math.sqrt(5.0) * res + 1e-9
    nxt = np.clip(np.arange(n)[:, None] + offsets[None, :], 0, n - 1)
    d_node = np.full(n, np.inf)
    d_edge = np.full((substeps, n, 16), np.inf)
    for ox, oy, r in np.asarray(obstacles, dtype=np.float64):
        near = np.flatnonzero((np.abs(px - ox) <= r + reach) & (np.abs(py - oy) <= r + reach))
        if near.size == 0:
            continue
        d_node[near] = np.minimum(d_node[near], np.hypot(px[near] - ox, py[near] - oy) - r)
        x0, y0 = px[near][:, None], py[near][:, None]
        x1, y1 = px[nxt[near]], py[nxt[near]]
        for k in range(1, substeps + 1):
            f = k / substeps
            d = np.hypot(x0 + f * (x1 - x0) - ox, y0 + f * (y1 - y0) - oy) - r
            d_edge[k - 1, near] = np.minimum(d_edge[k - 1, near], d)

    def rate(d):
        return np.where(d <= blue_scale * sd, p_blue,
                        np.where(d <= green_scale * sd, p_green, 0.0))

    node[:] = rate(d_node)
    acc = np.zeros((n, 16))
    for k in range(substeps):
        acc += rate(d_edge[k])
    edge[:] = (acc / substeps).ravel()
    return edge, node


def static_grid(scenario: Scenario) -> StaticGrid:
    """The static part of a problem: grid masks (eq. 11), goal region, geodesic distances.

    Cached on its inputs, so replans that only move the start or the vessels skip it.
    """
    key = _static_key(scenario)
    hit = _STATIC_CACHE.get(key)
    if hit is not None:
        return hit
    res = scenario.grid_resolution
    sd = scenario.ship_domain.usv_safety_distance
    nx, ny, free_node, free_edge, clear = grid.static_masks(
        scenario.bounds, res, scenario.static_obstacles, sd)
    nodes = np.arange(nx * ny)
    px = (scenario.bounds[0] + (nodes // ny) * res).astype(np.float64)
    py = (scenario.bounds[2] + (nodes % ny) * res).astype(np.float64)
    gx, gy = scenario.goal
    tol = scenario.optimizer.goal_tolerance
    goal_tol = tol if tol > 0 else math.sqrt(5.0) * res
    goal_mask = (np.hypot(px - gx, py - gy) <= goal_tol + 1e-9) & free_node
    if not goal_mask.any():
        raise ScenarioError('goal', [gx, gy], 'no free grid point within the goal tolerance '
                            f'({goal_tol:g} m) outside the static obstacles', scenario.source)
    geo = grid.geodesic_to(nx, ny, free_edge, res, np.flatnonzero(goal_mask))
    offsets = (grid.DIRS[:, 0] * ny + grid.DIRS[:, 1]).astype(np.int64)
    hd = np.where(np.isfinite(geo), geo, 1e9)
    nxt = np.clip(nodes[:, None] + offsets[None, :], 0, nx * ny - 1)
    detour = hd[nxt] - hd[:, None] + grid.DIR_LEN[None, :] * res
    log_move = np.where(free_edge, -np.log(np.maximum(detour, 0.0) + 0.5 * res), -np.inf)
    dom = scenario.ship_domain
    obstacles = scenario.static_obstacles if scenario.optimizer.island_zones else np.zeros((0, 3))
    sz_edge, sz_node = island_zone_rates(px, py, offsets, obstacles, sd, res,
                                         scenario.optimizer.substeps, dom.blue_scale,
                                         dom.green_scale, dom.p_blue, dom.p_green)
    st = StaticGrid(nx=nx, ny=ny, px=px, py=py, free_node=free_node,
                    free_edge=np.ascontiguousarray(free_edge),
                    clear_d=np.maximum(clear - sd, 1e-6), goal_mask=goal_mask, geo=geo,
                    offsets=offsets, log_move=np.ascontiguousarray(log_move.ravel()),
                    viable=viable_states(np.ascontiguousarray(free_edge), offsets, goal_mask),
                    sz_edge=sz_edge, sz_node=sz_node)
    if len(_STATIC_CACHE) >= 8:  # the scenario's grid and a few escape variants
        _STATIC_CACHE.pop(next(iter(_STATIC_CACHE)))
    _STATIC_CACHE[key] = st
    return st


@dataclass(frozen=True, eq=False)
class Problem:
    """Arrays of one planning problem; see :func:`build_problem`."""

    scenario: Scenario
    nx: int
    ny: int
    free_edge: np.ndarray
    clear: np.ndarray  # D**alpha_LS of eq. 21 (clearance beyond the safety distance)
    log_eta: np.ndarray
    eta_ls: np.ndarray
    hdist: np.ndarray
    px: np.ndarray
    py: np.ndarray
    offsets: np.ndarray
    log_move: np.ndarray
    viable: np.ndarray
    goal_mask: np.ndarray
    vessels: np.ndarray
    zone_p: np.ndarray
    speeds: np.ndarray
    power_W: np.ndarray
    accel_J: np.ndarray
    obj_w: np.ndarray
    prior: np.ndarray
    ip: np.ndarray
    fp: np.ndarray
    e_ref: float
    t_ref: float
    s1: float
    s2: float
    lower_bound_m: float
    free_node: np.ndarray
    turn_J: np.ndarray  # extra energy [J] per degree of heading change, per speed mode
    sz_edge: np.ndarray
    sz_node: np.ndarray

    @property
    def max_steps(self) -> int:
        return int(self.ip[I_MAX_STEPS])

    def kernel_args(self) -> tuple:
        return (self.free_edge, self.clear, self.log_eta, self.goal_mask, self.vessels,
                self.zone_p, self.speeds, self.power_W, self.accel_J, self.obj_w, self.prior,
                self.ip, self.fp, self.eta_ls, self.hdist, self.px, self.py, self.offsets,
                self.log_move, self.viable, self.turn_J, self.sz_edge, self.sz_node)

    @functools.cached_property
    def grid(self) -> Grid:
        """The scenario's grid (nodes, points, nearest node)."""
        return Grid.of(self.scenario)

    def node_xy(self, node) -> tuple[np.ndarray, np.ndarray]:
        """Point [m] of grid node ``node`` (flat index, or an array of them)."""
        return self.grid.point_of(node)

    def node_of(self, x: float, y: float) -> int:
        """Nearest grid node to (x, y) [m], clipped into the grid."""
        return self.grid.node_of(x, y)


def build_problem(scenario: Scenario, *, energy: tuple[np.ndarray, np.ndarray] | None = None,
                  start_time: float = 0.0) -> Problem:
    """Turn ``scenario`` into a :class:`Problem`.

    ``energy`` = (power_W[4], accel_J[4, 4]) overrides the vessel model's table (tests);
    ``start_time`` [s] shifts the vessels' predictions (their positions are at that time).
    """
    opt = scenario.optimizer
    dom = scenario.ship_domain
    res = scenario.grid_resolution
    st = static_grid(scenario)
    nx, ny, px, py, geo, goal_mask = st.nx, st.ny, st.px, st.py, st.geo, st.goal_mask
    x_min, _, y_min, _ = scenario.bounds
    gx, gy = scenario.goal
    sx, sy, sh, sv = scenario.start
    start = Grid.of(scenario).node_of(sx, sy)
    if not st.free_node[start]:
        raise ScenarioError('start', [sx, sy], 'its grid point is inside a static obstacle '
                            '(radius + safety distance)', scenario.source)
    start_dir = grid.nearest_direction(sh)
    if not st.viable[start * 16 + start_dir]:
        raise PlanningError(f'the goal {[gx, gy]} cannot be reached from the start {[sx, sy]} '
                            f'heading {math.degrees(sh):.0f} deg under the turn limit among the '
                            'static obstacles')
    lower = float(geo[start])
    if not math.isfinite(lower):
        raise PlanningError(f'the goal {[gx, gy]} cannot be reached from the start {[sx, sy]} '
                            'among the static obstacles at this grid resolution')
    if opt.heuristic in ('geodesic', 'progress'):
        hdist = geo
    else:
        hdist = np.hypot(px - gx, py - gy)
    with np.errstate(divide='ignore'):
        log_eta = np.where(np.isfinite(hdist), -np.log(hdist + res), -np.inf)
    eta_ls = np.exp(opt.beta_ls * log_eta)
    free_edge = st.free_edge
    clear_d = st.clear_d

    vessels = list(scenario.vessels)
    vpack = pack_vessels(vessels, dom)
    if start_time:
        vpack[:, 0] += vpack[:, 2] * start_time
        vpack[:, 1] += vpack[:, 3] * start_time

    if energy is None:
        energy = energy_table(scenario)
    power_W, accel_J = (np.array(a, dtype=np.float64, order='C') for a in energy)
    if power_W.shape != (4,) or accel_J.shape != (4, 4):
        raise ValueError('energy must be (power_W[4], accel_J[4, 4])')
    # read-only, as the vessel model's cached table is: numba compiles a kernel once per
    # signature, and a writable table (tests' own) cost a second compile of run_colony
    # (28 s in the test suite)
    power_W.flags.writeable = False
    accel_J.flags.writeable = False
    straight = math.hypot(gx - sx, gy - sy)
    t_ref = straight / SPEED_MODES[2]
    e_ref = power_W[2] * t_ref
    s1, s2 = normalisation(e_ref, t_ref)
    w = scenario.weights
    obj_w = np.array([w.energy * s1, w.time * s2, w.collision, w.delta_teta,
                      w.penalty_collision, w.penalty_stop])
    max_steps = opt.max_steps or max(60, int(4 * straight / res))

    ip = np.zeros(N_IP, dtype=np.int64)
    ip[I_NX], ip[I_NY] = nx, ny
    ip[I_START] = start
    ip[I_START_DIR] = start_dir
    ip[I_START_MODE] = nearest_mode(SPEED_MODES, sv)
    ip[I_MAX_STEPS] = max_steps
    ip[I_SUBSTEPS] = opt.substeps
    ip[I_MAX_STOPS] = opt.max_stop_steps
    ip[I_POP] = opt.population
    ip[I_NDEP] = opt.n_deposit
    ip[I_NQ] = opt.n_q
    ip[I_NBEST] = opt.n_best
    ip[I_PSO_K] = opt.pso_waypoints
    ip[I_ELITIST] = int(opt.elitist)
    ip[I_HEUR] = 1 if opt.heuristic == 'progress' else 0
    ip[I_TURN_SPACING] = opt.turn_spacing
    ip[I_DEP_ROWS] = 1 if opt.deposit == 'row' else 0
    ip[I_LS_VESSELS] = 1 if opt.ls_clearance == 'all' else 0
    ip[I_ESCAPE_OUT] = int(opt.escape_outward)
    fp = np.zeros(N_FP)
    fp[F_XMIN], fp[F_YMIN], fp[F_RES] = x_min, y_min, res
    fp[F_XMAX], fp[F_YMAX] = scenario.bounds[1], scenario.bounds[3]
    fp[F_STOP_DT] = opt.stop_duration
    fp[F_ALPHA], fp[F_BETA0], fp[F_BETA1] = opt.alpha, opt.beta_start, opt.beta_end
    fp[F_EVAP], fp[F_Q], fp[F_TAU0], fp[F_TAU_MIN] = opt.evaporation, opt.q, opt.tau0, opt.tau_min
    fp[F_ALPHA_LS], fp[F_BETA_LS] = opt.alpha_ls, opt.beta_ls
    fp[F_BLUE2], fp[F_GREEN2] = dom.blue_scale ** 2, dom.green_scale ** 2
    fp[F_GOAL_X], fp[F_GOAL_Y] = gx, gy
    fp[F_PSO_W], fp[F_PSO_C1], fp[F_PSO_C2] = opt.pso_inertia, opt.pso_cognitive, opt.pso_social
    return Problem(
        scenario=scenario, nx=nx, ny=ny, free_edge=free_edge,
        clear=clear_d ** opt.alpha_ls, log_eta=log_eta, eta_ls=eta_ls,
        hdist=np.where(np.isfinite(geo), geo, 1e9), px=px, py=py, offsets=st.offsets,
        log_move=st.log_move, viable=st.viable, goal_mask=goal_mask, vessels=vpack,
        zone_p=np.array([dom.p_red, dom.p_blue, dom.p_green]),
        speeds=np.array(SPEED_MODES, dtype=np.float64), power_W=power_W, accel_J=accel_J,
        obj_w=obj_w, prior=np.array(opt.speed_prior, dtype=np.float64), ip=ip, fp=fp,
        e_ref=float(e_ref), t_ref=float(t_ref), s1=s1, s2=s2, lower_bound_m=lower,
        free_node=st.free_node, turn_J=np.array(opt.turn_energy, dtype=np.float64),
        sz_edge=st.sz_edge, sz_node=st.sz_node)
