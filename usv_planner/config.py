"""The planner node's validated configuration (rclpy-free), and the one way to build the
planner it describes.

:class:`PlannerConfig` has one field per parameter of :data:`usv_planner.parameters.
PARAMETERS` (the fields are made from that table, so a parameter is declared once);
:meth:`PlannerConfig.flight_planner` builds the :class:`~usv_planner.flight.FlightPlanner`
that ``planner_node`` runs. :func:`planner_for` is the same for a user of the Python API::

    from usv_planner.config import planner_for
    planner = planner_for('config/workspace1.yaml', seed=3)
    flight = planner.replan(0.0, state, tracks, None, goal)
"""

from __future__ import annotations

import math
from dataclasses import make_dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from usv_interfaces_py.params import ConfigError, check_output_path, validate_values
from usv_interfaces_py.plausibility import goal_in_island
from usv_interfaces_py.scenario import (ScenarioError, load_scenario, scenario_from_dict,
                                        vessel_params_path)
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.manoeuvring import check_grid_suits_vessel
from usv_sim.simulation import default_goal_tolerance

from .errors import ReplannerError
from .flight import FlightParams, FlightPlanner, vessel_defaults
from .optimizers import ALGORITHMS
from .parameters import PARAMETERS, PKG_CONFIG
from .replanner import Replanner
from .schedule import ReplanSchedule

__all__ = ['PlannerConfig', 'ConfigError', 'planner_for', 'resolve_scenario_path']

#: the frozen dataclass of the table's fields (name, type of the default, default)
_Fields = make_dataclass('_Fields', [(p.name, type(p.default), p.default) for p in PARAMETERS],
                         frozen=True)


class PlannerConfig(_Fields):
    """The planner node's parameters, validated: one field per row of :data:`PARAMETERS`
    (which holds their defaults, units and ranges, and from which the fields are made); build
    with :meth:`from_values` (or :meth:`defaults`)."""

    @property
    def goal(self) -> tuple[float, float] | None:
        if math.isfinite(self.goal_x) and math.isfinite(self.goal_y):
            return (self.goal_x, self.goal_y)
        return None

    @classmethod
    def defaults(cls) -> PlannerConfig:
        return cls.from_values({})

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> PlannerConfig:
        """Validate ``{name: value}`` (missing names take their defaults); raises ConfigError
        naming the first bad parameter."""
        config = cls(**validate_values(PARAMETERS, values))
        config.validate()
        return config

    def validate(self) -> None:
        """Raise ConfigError naming the first bad parameter (the checks beyond the table)."""
        if self.algorithm not in ALGORITHMS:
            raise ConfigError('algorithm', self.algorithm,
                              f'must be one of {", ".join(ALGORITHMS)}')
        for name in ('w_energy', 'w_time', 'w_collision', 'w_delta_teta'):
            v = getattr(self, name)
            if v != -1.0 and not v >= 0.0:
                raise ConfigError(name, v, 'must be >= 0 (or -1 for the scenario\'s weight)')
        if math.isfinite(self.goal_x) != math.isfinite(self.goal_y):
            name = 'goal_y' if math.isfinite(self.goal_x) else 'goal_x'
            raise ConfigError(name, getattr(self, name),
                              'set both goal_x and goal_y, or neither (NaN)')
        if self.record:
            check_output_path('record', self.record, directory=True)
        if self.turn_radius != -1.0 and self.turn_radius < 0:
            raise ConfigError('turn_radius', self.turn_radius, 'must be >= 0 (or -1 for the '
                              'default)')

    def vessel(self, base):
        """The vessel parameters the base scenario names (raises ConfigError)."""
        try:
            return load_vessel_params(vessel_params_path(base))
        except (FileNotFoundError, ValueError, ScenarioError) as exc:
            raise ConfigError('scenario', self.scenario, f'vessel parameters: {exc}') from None

    def goal_tolerance_m(self, base) -> float:
        """The goal tolerance [m]: the parameter, or one hull length (as the simulator)."""
        if self.goal_tolerance > 0:
            return self.goal_tolerance
        return default_goal_tolerance(self.vessel(base))

    def schedule(self, base) -> ReplanSchedule:
        """The replan schedule these parameters describe (goals checked against ``base``)."""
        return ReplanSchedule(self.replan_period, input_timeout_s=self.input_timeout,
                              goal=self.goal, drop_late=self.drop_late_replans,
                              max_stamp_jump_s=self.max_stamp_jump, bounds=base.bounds,
                              chart=(base.static_obstacles if self.use_scenario_obstacles
                                     else None),
                              safety_distance_m=base.ship_domain.usv_safety_distance,
                              max_jump_speed_mps=self.max_odom_speed,
                              reanchor_s=self.odom_reanchor)

    def flight_planner(self, base) -> FlightPlanner:
        """The FlightPlanner these parameters describe, on the base scenario ``base``
        (raises ConfigError; a grid the vessel cannot fly is refused here, SPEC §6)."""
        params = self.vessel(base)
        why = check_grid_suits_vessel(base.grid_resolution, params)
        if why:
            raise ConfigError('scenario', self.scenario, why)
        margin, radius = vessel_defaults(params, tracking_allowance_m=self.tracking_allowance)
        try:
            replanner = Replanner(base, algorithm=self.algorithm,
                                  iterations_per_replan=self.iterations,
                                  time_budget_s=self.time_budget, seed=self.seed,
                                  use_scenario_obstacles=self.use_scenario_obstacles,
                                  escape_scale=self.escape_scale, margin_m=margin,
                                  time_margin_s=self.time_margin)
            flight = FlightParams(commit_horizon_s=self.commit_horizon,
                                  replace_margin=self.replace_margin,
                                  deviation_m=self.deviation_limit,
                                  turn_radius_m=radius if self.turn_radius < 0
                                  else self.turn_radius, colregs=self.colregs)
        except ReplannerError as exc:
            raise ConfigError('planner', None, str(exc)) from None
        return FlightPlanner(replanner, flight)

    def load_scenario(self):
        """The base scenario with the overrides applied (raises ConfigError)."""
        try:
            base = load_scenario(self.scenario)
        except ScenarioError as exc:
            detail = exc.reason if exc.field == 'scenario' else str(exc)
            raise ConfigError('scenario', self.scenario, detail) from None
        weights = base.weights
        for name, field_name in (('w_energy', 'energy'), ('w_time', 'time'),
                                 ('w_collision', 'collision'),
                                 ('w_delta_teta', 'delta_teta')):
            v = getattr(self, name)
            if v >= 0.0:
                weights = replace(weights, **{field_name: v})
        base = replace(base, weights=weights)
        if self.grid_resolution > 0:
            data = yaml.safe_load(Path(self.scenario).read_text())
            data['grid_resolution'] = self.grid_resolution
            try:
                base = replace(scenario_from_dict(data, source=self.scenario), weights=weights)
            except ScenarioError as exc:
                raise ConfigError('grid_resolution', self.grid_resolution, str(exc)) from None
        if self.goal is not None:
            x0, x1, y0, y1 = base.bounds
            if not (x0 <= self.goal_x <= x1 and y0 <= self.goal_y <= y1):
                raise ConfigError('goal_x/goal_y', (self.goal_x, self.goal_y),
                                  f'outside the scenario bounds {list(base.bounds)}')
            why = goal_in_island(self.goal, base.static_obstacles,
                                 base.ship_domain.usv_safety_distance)
            if why is not None:
                raise ConfigError('goal_x/goal_y', (self.goal_x, self.goal_y), why)
        return base


def resolve_scenario_path(path: str) -> str:
    """``path`` as given if it exists, else relative to this package's ``config/`` parent
    (so ``config/workspace1.yaml`` works from any directory), else unchanged."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return str(p)
    for base in (PKG_CONFIG.parent, PKG_CONFIG):
        if (base / p).exists():
            return str(base / p)
    return path


def planner_for(scenario: str, **values: Any) -> FlightPlanner:
    """The planner ``planner_node`` runs with these parameters (``{name: value}`` of
    :data:`~usv_planner.parameters.PARAMETERS`; the others take their defaults) on the
    scenario file ``scenario``. Raises ConfigError naming a bad parameter."""
    config = PlannerConfig.from_values({**values, 'scenario': resolve_scenario_path(scenario)})
    return config.flight_planner(config.load_scenario())
