"""Scenario files: the workspace, the USV's start and goal, obstacles, vessels and parameters.

A scenario is a YAML mapping with the sections below; every key is checked, and a wrong file is
refused with a :class:`ScenarioError` that names the field and the value.

Frames are REP 103/105: ``map`` is a local ENU frame in metres; headings are degrees
counter-clockwise from +x in the file and radians in :class:`Scenario`.

```yaml
name: workspace1
bounds: {x_min: 0, x_max: 1000, y_min: 0, y_max: 1000}     # [m]
grid_resolution: 10.0                                        # [m per cell]
start: {x: 50, y: 500, heading_deg: 0, speed: 5.0}           # [m], [deg], [m/s]
goal: {x: 950, y: 500}
static_obstacles: [[x, y, radius], ...]                      # [m]
vessels:
  - {id: 1, x: .., y: .., heading_deg: .., speed: .., length: .., beam: ..,
     route: [[x, y], ...], behaviour: colregs}              # route, behaviour optional
ship_domain: {...}    # eq. 10-15, see ShipDomain
weights: {...}        # eq. 17, 20, see Weights
optimizer: {...}      # §4.1, §5, §6.1, see OptimizerParams
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

#: The paper's four speed modes [m/s]: stop, decelerate, normal, accelerate (§3).
SPEED_MODES = (0.0, 2.5, 5.0, 7.5)


class ScenarioError(ValueError):
    """A scenario file or mapping is invalid; the message names the field and the value."""

    def __init__(self, field_name: str, value: Any, reason: str, source: str | None = None):
        self.field = field_name
        self.value = value
        self.reason = reason
        self.source = source
        where = f'{source}: ' if source else ''
        super().__init__(f'{where}{field_name} = {value!r}: {reason}')


@dataclass(frozen=True)
class ShipDomain:
    """Elliptical, speed-dependent ship domains and their zones (eq. 10-15, §4.4).

    ``t_sample`` is the domain's sampling time t of eq. 13-14 [s]; ``r_min`` and ``dislimit``
    [m] as in eq. 12-14. The red zone is the domain itself (P = 1, infeasible); blue and green
    are the domain scaled by ``blue_scale`` and ``green_scale`` with probabilities ``p_blue`` and
    ``p_green``. ``usv_safety_distance`` is the USV's own SD of eq. 10-11 [m], added to every
    obstacle's radius and every domain axis. ``side_ratio`` is our reading of the unstated side
    extent: clamp(side_ratio V t, r_min, Dislimit) (1 = the first reading, under which a
    domain is never longer than wide; ship-scale scenarios use 0.5, so that a vessel at
    speed has the longer extent ahead, as the paper intends; see
    :func:`usv_interfaces_py.domain.ship_domain_axes`).
    """

    t_sample: float = 10.0
    r_min: float = 20.0
    dislimit: float = 80.0
    blue_scale: float = 1.5
    green_scale: float = 2.0
    p_red: float = 1.0
    p_blue: float = 0.5e-4
    p_green: float = 0.25e-4
    usv_safety_distance: float = 10.0
    side_ratio: float = 1.0
    #: planning only (SPEC §7, like the hull margin): fore and stern extents grow by the
    #: vessel's speed times this [s], so that a USV a little late or early on its plan stays
    #: out of a domain it was planned to cross ahead of or behind; 0 in every judged domain
    time_margin_s: float = 0.0


@dataclass(frozen=True)
class Weights:
    """Weights of the objective (eq. 17 and our reading of eq. 20, SPEC §5)."""

    energy: float = 0.3  # W1
    time: float = 0.2  # W2
    collision: float = 1.0  # W3
    delta_teta: float = 0.1  # W4
    penalty_collision: float = 1.0  # W_collision of eq. 20
    penalty_stop: float = 0.01  # W_stop of eq. 20 [1/s]


#: Extra energy [J] per degree of grid heading change at each speed mode (stop, 2.5, 5,
#: 7.5 m/s), measured by ``bench/bench_turn_energy.py``: the simulator flying filleted
#: zig-zag plans against the planner's straight-surge estimate (#10 item 2).
TURN_ENERGY_J_PER_DEG = (0.0, 4.17e6, 10.4e6, 22.1e6)


@dataclass(frozen=True)
class OptimizerParams:
    """Optimizer parameters; defaults are the paper's §6.1 settings where it gives them.

    Our additions, each documented in the README: ``tau_min`` (a pheromone floor, MAX-MIN
    style, so that evaporation at lambda = 0.5 neither underflows nor freezes exploration),
    ``heuristic`` (``progress``: eta = 1 / (the move's detour from the geodesic distance to the
    goal + res/2); ``geodesic``: eta = 1 / (geodesic distance to the goal + res);
    ``euclidean``: the straight-line distance), ``elitist`` (the best-so-far path deposits
    too), ``stop_duration`` (how long one stop step waits [s]), ``max_steps``
    (0 = automatic: four times the straight-line step count), ``n_best`` (neighbours per
    superior ant in ACOLS; the paper does not give it).
    """

    population: int = 30
    iterations: int = 10000
    alpha: float = 1.0
    beta_start: float = 1.0
    beta_end: float = 2.0
    evaporation: float = 0.5  # lambda of eq. 1
    q: float = 0.5  # Q of eq. 2
    tau0: float = 0.5
    tau_min: float = 0.05
    elitist: bool = False
    n_deposit: int = 3  # the j = 1..3 best ants of eq. 2
    n_q: int = 3  # superior ants for local search (§6.1)
    n_best: int = 3  # neighbours per superior ant (§5)
    alpha_ls: float = 1.0  # eq. 21
    beta_ls: float = 2.0  # eq. 21
    heuristic: str = 'progress'
    stop_duration: float = 2.0  # [s]
    max_stop_steps: int = 15
    max_steps: int = 0
    turn_spacing: int = 1  # steps between turns; 1 = the paper (a turn may follow any step)
    speed_prior: tuple[float, float, float, float] = (0.2, 1.0, 1.0, 1.0)
    substeps: int = 3
    goal_tolerance: float = 0.0  # [m]; 0 = one knight step (sqrt(5) cells)
    pso_waypoints: int = 6
    pso_inertia: float = 0.7298
    pso_cognitive: float = 1.49618
    pso_social: float = 1.49618
    # #10 (the cost model): readings with the first one still selectable
    deposit: str = 'point'  # eq. 2 once per point of a path ('row': once per row, stops repeat)
    island_zones: bool = True  # blue/green rings beyond radius + SD carry P_i C_i (eq. 18)
    ls_clearance: str = 'all'  # eq. 21's D: islands and predicted vessels ('islands': islands)
    turn_energy: tuple[float, float, float, float] = TURN_ENERGY_J_PER_DEG
    # escape plans: a move inside a red zone is allowed when it leads out of it
    escape_outward: bool = False


@dataclass(frozen=True)
class Vessel:
    """A moving vessel: pose [m, rad], speed [m/s], size [m], optional route [m]."""

    id: int
    x: float
    y: float
    heading: float
    speed: float
    length: float
    beam: float
    route: tuple[tuple[float, float], ...] = ()
    #: how the simulator moves it (one of :data:`BEHAVIOURS`): '' (along ``route``, or
    #: straight on without one), 'straight' (straight on, any route ignored), 'route' (along
    #: ``route``, which it must have) or 'colregs' (along its route or straight on, and gives
    #: way to the USV by the rules, SPEC §8; see usv_sim.traffic)
    behaviour: str = ''
    #: the planner's COLREG role for this vessel (usv_interfaces_py.colregs; '' = none):
    #: shapes its planning domain only, never read from a scenario file
    role: str = ''


@dataclass(frozen=True)
class Scenario:
    name: str
    bounds: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max [m]
    grid_resolution: float  # [m]
    start: tuple[float, float, float, float]  # x [m], y [m], heading [rad], speed [m/s]
    goal: tuple[float, float]  # [m]
    static_obstacles: np.ndarray  # (n, 3): x, y, radius [m]
    vessels: tuple[Vessel, ...]
    ship_domain: ShipDomain = field(default_factory=ShipDomain)
    weights: Weights = field(default_factory=Weights)
    optimizer: OptimizerParams = field(default_factory=OptimizerParams)
    vessel_params: str = 'cybership2.yaml'
    source: str | None = None

    def with_optimizer(self, **changes: Any) -> Scenario:
        return replace(self, optimizer=replace(self.optimizer, **changes))

    def without_vessels(self) -> Scenario:
        return replace(self, vessels=(), name=self.name + '_no_vessels')


_TOP_KEYS = {'name', 'bounds', 'grid_resolution', 'start', 'goal', 'static_obstacles',
             'vessels', 'ship_domain', 'weights', 'optimizer', 'vessel_params'}
_VESSEL_KEYS = {'id', 'x', 'y', 'heading_deg', 'speed', 'length', 'beam', 'route', 'behaviour'}
#: the values of a vessel's ``behaviour:`` key (absent = '' = along its route, else straight)
BEHAVIOURS = ('straight', 'route', 'colregs')


def _num(value: Any, name: str, src: str | None, *, positive: bool = False,
         non_negative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(name, value, 'must be a number', src)
    v = float(value)
    if not math.isfinite(v):
        raise ScenarioError(name, value, 'must be finite', src)
    if positive and v <= 0:
        raise ScenarioError(name, value, 'must be > 0', src)
    if non_negative and v < 0:
        raise ScenarioError(name, value, 'must be >= 0', src)
    return v


def _mapping(value: Any, name: str, src: str | None, allowed: set[str],
             required: set[str] = frozenset()) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ScenarioError(name, value, 'must be a mapping', src)
    for key in value:
        if key not in allowed:
            raise ScenarioError(f'{name}.{key}', value[key],
                                f'unknown key (allowed: {", ".join(sorted(allowed))})', src)
    for key in sorted(required):
        if key not in value:
            raise ScenarioError(f'{name}.{key}', None, 'missing', src)
    return value


def _dataclass_section(cls: type, value: Any, name: str, src: str | None) -> Any:
    if value is None:
        return cls()
    allowed = {f.name for f in fields(cls)}
    data = _mapping(value, name, src, allowed)
    defaults = cls()
    out = {}
    for key, raw in data.items():
        default = getattr(defaults, key)
        fname = f'{name}.{key}'
        if isinstance(default, bool):
            if not isinstance(raw, bool):
                raise ScenarioError(fname, raw, 'must be true or false', src)
            out[key] = raw
        elif isinstance(default, int):
            if isinstance(raw, bool) or not isinstance(raw, int):
                raise ScenarioError(fname, raw, 'must be an integer', src)
            if raw < 0:
                raise ScenarioError(fname, raw, 'must be >= 0', src)
            out[key] = raw
        elif isinstance(default, float):
            out[key] = _num(raw, fname, src, non_negative=True)
        elif isinstance(default, str):
            if not isinstance(raw, str):
                raise ScenarioError(fname, raw, 'must be a string', src)
            out[key] = raw
        elif isinstance(default, tuple):
            if not isinstance(raw, (list, tuple)) or len(raw) != len(default):
                raise ScenarioError(fname, raw, f'must be a list of {len(default)} numbers', src)
            out[key] = tuple(_num(r, f'{fname}[{i}]', src, non_negative=True)
                             for i, r in enumerate(raw))
        else:  # pragma: no cover - every field has one of the types above
            out[key] = raw
    return cls(**out)


def _check_optimizer(opt: OptimizerParams, src: str | None) -> None:
    if opt.population < 1:
        raise ScenarioError('optimizer.population', opt.population, 'must be >= 1', src)
    if opt.heuristic not in ('geodesic', 'euclidean', 'progress'):
        raise ScenarioError('optimizer.heuristic', opt.heuristic,
                            "must be 'geodesic', 'euclidean' or 'progress'", src)
    if not 0.0 <= opt.evaporation <= 1.0:
        raise ScenarioError('optimizer.evaporation', opt.evaporation, 'must be in [0, 1]', src)
    if opt.n_q * opt.n_best >= opt.population:
        raise ScenarioError('optimizer.n_best', opt.n_best,
                            f'n_q * n_best must be < population ({opt.population})', src)
    if opt.turn_spacing < 1:
        raise ScenarioError('optimizer.turn_spacing', opt.turn_spacing, 'must be >= 1', src)
    if opt.substeps < 1:
        raise ScenarioError('optimizer.substeps', opt.substeps, 'must be >= 1', src)
    if opt.pso_waypoints < 1:
        raise ScenarioError('optimizer.pso_waypoints', opt.pso_waypoints, 'must be >= 1', src)
    if opt.deposit not in ('point', 'row'):
        raise ScenarioError('optimizer.deposit', opt.deposit, "must be 'point' or 'row'", src)
    if opt.ls_clearance not in ('all', 'islands'):
        raise ScenarioError('optimizer.ls_clearance', opt.ls_clearance,
                            "must be 'all' or 'islands'", src)
    if opt.stop_duration <= 0:
        raise ScenarioError('optimizer.stop_duration', opt.stop_duration, 'must be > 0', src)


def _point(value: Any, name: str, src: str | None, n: int = 2) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ScenarioError(name, value, f'must be a list of {n} numbers', src)
    return tuple(_num(v, f'{name}[{i}]', src) for i, v in enumerate(value))


def scenario_from_dict(data: Any, source: str | None = None) -> Scenario:
    """Validate a parsed scenario mapping and build a :class:`Scenario`."""
    src = source
    data = _mapping(data, 'scenario', src, _TOP_KEYS,
                    {'bounds', 'grid_resolution', 'start', 'goal'})
    b = _mapping(data['bounds'], 'bounds', src, {'x_min', 'x_max', 'y_min', 'y_max'},
                 {'x_min', 'x_max', 'y_min', 'y_max'})
    bounds = tuple(_num(b[k], f'bounds.{k}', src) for k in ('x_min', 'x_max', 'y_min', 'y_max'))
    if bounds[1] <= bounds[0]:
        raise ScenarioError('bounds.x_max', bounds[1], f'must be > x_min ({bounds[0]})', src)
    if bounds[3] <= bounds[2]:
        raise ScenarioError('bounds.y_max', bounds[3], f'must be > y_min ({bounds[2]})', src)
    res = _num(data['grid_resolution'], 'grid_resolution', src, positive=True)
    cells = ((bounds[1] - bounds[0]) / res + 1) * ((bounds[3] - bounds[2]) / res + 1)
    if cells > 4_000_000:
        raise ScenarioError('grid_resolution', res, f'gives {int(cells)} grid points; '
                            'use a coarser grid (at most 4,000,000 points)', src)

    s = _mapping(data['start'], 'start', src, {'x', 'y', 'heading_deg', 'speed'}, {'x', 'y'})
    start = (_num(s['x'], 'start.x', src), _num(s['y'], 'start.y', src),
             math.radians(_num(s.get('heading_deg', 0.0), 'start.heading_deg', src)),
             _num(s.get('speed', 5.0), 'start.speed', src, non_negative=True))
    g = _mapping(data['goal'], 'goal', src, {'x', 'y'}, {'x', 'y'})
    goal = (_num(g['x'], 'goal.x', src), _num(g['y'], 'goal.y', src))
    for label, (px, py) in (('start', start[:2]), ('goal', goal)):
        if not bounds[0] <= px <= bounds[1]:
            raise ScenarioError(f'{label}.x', px, f'is outside bounds [{bounds[0]}, {bounds[1]}]',
                                src)
        if not bounds[2] <= py <= bounds[3]:
            raise ScenarioError(f'{label}.y', py, f'is outside bounds [{bounds[2]}, {bounds[3]}]',
                                src)

    domain = _dataclass_section(ShipDomain, data.get('ship_domain'), 'ship_domain', src)
    weights = _dataclass_section(Weights, data.get('weights'), 'weights', src)
    opt = _dataclass_section(OptimizerParams, data.get('optimizer'), 'optimizer', src)
    _check_optimizer(opt, src)
    for key in ('t_sample', 'r_min', 'dislimit', 'side_ratio'):
        if getattr(domain, key) <= 0:
            raise ScenarioError(f'ship_domain.{key}', getattr(domain, key), 'must be > 0', src)
    if not domain.time_margin_s >= 0:
        raise ScenarioError('ship_domain.time_margin_s', domain.time_margin_s, 'must be >= 0',
                            src)
    if not 1.0 <= domain.blue_scale <= domain.green_scale:
        raise ScenarioError('ship_domain.green_scale', domain.green_scale,
                            f'need 1 <= blue_scale ({domain.blue_scale}) <= green_scale', src)

    obstacles = []
    raw_obs = data.get('static_obstacles') or []
    if not isinstance(raw_obs, list):
        raise ScenarioError('static_obstacles', raw_obs, 'must be a list of [x, y, radius]', src)
    sd = domain.usv_safety_distance
    for i, item in enumerate(raw_obs):
        x, y, r = _point(item, f'static_obstacles[{i}]', src, 3)
        if r <= 0:
            raise ScenarioError(f'static_obstacles[{i}].radius', r, 'must be > 0', src)
        for label, (px, py) in (('start', start[:2]), ('goal', goal)):
            if math.hypot(px - x, py - y) <= r + sd:
                raise ScenarioError(
                    f'{label}', [px, py],
                    f'is inside static_obstacles[{i}] = {[x, y, r]} (radius + safety distance '
                    f'{r + sd:g} m)', src)
        obstacles.append((x, y, r))

    vessels = []
    raw_v = data.get('vessels') or []
    if not isinstance(raw_v, list):
        raise ScenarioError('vessels', raw_v, 'must be a list of vessels', src)
    ids = set()
    for i, item in enumerate(raw_v):
        name = f'vessels[{i}]'
        v = _mapping(item, name, src, _VESSEL_KEYS,
                     {'x', 'y', 'heading_deg', 'speed', 'length', 'beam'})
        vid = v.get('id', i + 1)
        if isinstance(vid, bool) or not isinstance(vid, int) or vid < 0:
            raise ScenarioError(f'{name}.id', vid, 'must be an integer >= 0', src)
        if vid in ids:
            raise ScenarioError(f'{name}.id', vid, 'is used by another vessel', src)
        ids.add(vid)
        route = tuple(_point(p, f'{name}.route[{j}]', src) for j, p in
                      enumerate(v.get('route') or []))
        behaviour = v.get('behaviour', '')
        if 'behaviour' in v and behaviour not in BEHAVIOURS:
            raise ScenarioError(f'{name}.behaviour', behaviour,
                                f'must be one of {", ".join(BEHAVIOURS)}', src)
        if behaviour == 'route' and not route:
            raise ScenarioError(f'{name}.behaviour', behaviour,
                                'needs a route (give the vessel route: [[x, y], ...])', src)
        vessels.append(Vessel(
            id=vid, x=_num(v['x'], f'{name}.x', src), y=_num(v['y'], f'{name}.y', src),
            heading=math.radians(_num(v['heading_deg'], f'{name}.heading_deg', src)),
            speed=_num(v['speed'], f'{name}.speed', src, non_negative=True),
            length=_num(v['length'], f'{name}.length', src, positive=True),
            beam=_num(v['beam'], f'{name}.beam', src, positive=True),
            route=route, behaviour=behaviour))
    vp = data.get('vessel_params', 'cybership2.yaml')
    if not isinstance(vp, str):
        raise ScenarioError('vessel_params', vp, 'must be a file name', src)
    name = data.get('name', Path(source).stem if source else 'scenario')
    return Scenario(name=str(name), bounds=bounds, grid_resolution=res, start=start, goal=goal,
                    static_obstacles=np.array(obstacles, dtype=np.float64).reshape(-1, 3),
                    vessels=tuple(vessels), ship_domain=domain, weights=weights, optimizer=opt,
                    vessel_params=vp, source=source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ScenarioError('scenario', str(p), f'cannot be read ({exc.strerror})') from None
    except UnicodeDecodeError as exc:
        raise ScenarioError('scenario', str(p), f'is not a text (UTF-8) file: byte {exc.start} '
                            f'is 0x{exc.object[exc.start]:02x}') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError('scenario', str(p), f'is not valid YAML ({exc})'.replace('\n', ' ')) \
            from None
    return scenario_from_dict(data, source=str(p))


def vessel_params_path(scenario: Scenario) -> Path:
    """Where the scenario's vessel-parameter file is: beside the scenario, else in config/."""
    candidates = []
    if scenario.source:
        candidates.append(Path(scenario.source).parent / scenario.vessel_params)
    candidates.append(Path(__file__).resolve().parent.parent / 'config' / scenario.vessel_params)
    for c in candidates:
        if c.exists():
            return c
    raise ScenarioError('vessel_params', scenario.vessel_params,
                        'file not found (looked in '
                        f'{", ".join(str(c.parent) for c in candidates)})',
                        scenario.source)
