"""The simulator node's parameters: declared once here, turned into one frozen config object.

:data:`PARAMETERS` is the single table of the node's ROS parameters (name, default, unit,
description, range) in the one table format of :mod:`usv_interfaces_py.params`;
:mod:`usv_sim.node` declares exactly these, and ``config/simulator.yaml`` lists them.
:meth:`SimulatorConfig.from_values` validates a ``{name: value}`` mapping and raises
:class:`ConfigError` (one line naming the parameter and the value) on a bad one.
This module imports no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from usv_interfaces_py.params import ConfigError, Param, check_output_path, validate_values

#: the traffic modes of usv_sim.traffic (not imported from there: this module stays light)
TRAFFIC_MODES = ('passive', 'compliant', 'mixed')

__all__ = ['PARAMETERS', 'SimulatorConfig']

#: Default scenario: looked up in the config directories when not a path (see
#: :func:`resolve_config_file`).
DEFAULT_SCENARIO = 'workspace1.yaml'


PARAMETERS: tuple[Param, ...] = (
    Param('scenario', DEFAULT_SCENARIO,
          'scenario YAML: a path, or a file name looked up in ./config, the repository\'s '
          'config/ and the installed share/usv_planner/config'),
    Param('vessel_params', '',
          'vessel-parameter YAML (CyberShip II); empty = the file the scenario names'),
    Param('dt', 0.05, 'integration step [s of sim time]', 0.001, 1.0),
    Param('real_time_factor', 10.0,
          'sim seconds per wall second; 0 or negative = as fast as possible'),
    Param('publish_rate', 10.0,
          '/usv/odom, /obstacles/tracks and /usv/power rate [Hz of sim time]; at most 1/dt',
          0.01, 1000.0),
    Param('time_limit', 600.0, 'end of the run [s of sim time]', 0.0, 1.0e7),
    Param('exit_on_finish', True,
          'write the summary and exit 0 when the goal is reached or time_limit passes '
          '(false: write it then and keep simulating until SIGINT/SIGTERM)'),
    Param('summary_path', '',
          'summary JSON file; empty = <record>/summary.json if record is set, else none'),
    Param('record', '', 'directory for an MCAP rosbag2 bag (must not exist); empty = off'),
    Param('tracker_sigma_pos', 0.0,
          'tracker noise on the vessels\' x, y in /obstacles/tracks [m] (1 sigma)', 0.0, 1.0e4),
    Param('tracker_sigma_vel', 0.0,
          'tracker noise on the vessels\' vx, vy in /obstacles/tracks [m/s] (1 sigma)',
          0.0, 1.0e3),
    Param('seed', 0, 'seed of the tracker-noise generator', 0, 2**31 - 1),
    Param('wait_for_plan', 600.0,
          'hold the clock, the traffic and the USV at the start until the first plan arrives '
          'or the planner reports on /diagnostics, for at most this long [s wall] (a cold JIT '
          'compile then changes nothing); the USV then stays frozen until the first plan; 0 = '
          'do not wait', 0.0, 1.0e7),
    Param('wait_for_live', False,
          'while holding for the first plan (wait_for_plan), also wait until the live bridge '
          '(usv_demo --foxglove) has matched every topic it serves: a bridge matched after '
          'the clock started gets only the last messages its transient-local history keeps'),
    Param('goal_tolerance', 0.0,
          'distance to the goal that counts as reached [m]; 0 = one USV length (SPEC §7)',
          0.0, 1.0e5),
    Param('plan_max_age', 60.0,
          'a /plan stamped (header) more than this before the sim time, or whose poses all '
          'lie that far in the past, is refused [s of sim time]', 0.0, 1.0e7),
    Param('lockstep_period', 0.0,
          'lockstep with the planner: the planner\'s replan_period [s of sim time]. After '
          'publishing the inputs of each replan (the first state stamped after a multiple of '
          'it) the clock holds until the planner reports that replan on /diagnostics and its '
          'plan, if it published one, has arrived, so that a plan takes effect when it was '
          'planned for however long it took in wall time (as in bench_closed_loop); 0 = off '
          '(plans take effect when they arrive)', 0.0, 1.0e7),
    Param('lockstep_timeout', 10.0,
          'longest hold for one replan in lockstep [s wall]; then the clock goes on with a '
          'warning', 0.0, 1.0e6),
    Param('run_id', '',
          'the run this simulator belongs to (usv_demo sets it, and the planner\'s run_id, to '
          '<scenario>:<start time>:<pid>): only planner reports on /diagnostics carrying it '
          'count for readiness and lockstep; empty = any planner\'s'),
    Param('traffic', 'passive',
          'vessel behaviours (usv_sim.traffic.with_traffic): passive = as in the scenario '
          'file, compliant = every vessel gives way to the USV by the rules, mixed = vessels '
          'with odd ids do, even ids do not'),
    Param('scene_period', 5.0,
          '/scene/markers period [s of sim time]: the islands and their margins, the USV\'s and '
          'the vessels\' hulls, the vessels\' red/blue/green zones, the plan in force and the '
          'flown track, for RViz, Foxglove and bag viewers; 0 = off', 0.0, 3600.0),
)

@dataclass(frozen=True)
class SimulatorConfig:
    """Validated simulator settings (see :data:`PARAMETERS` for meaning and units)."""

    scenario: str
    vessel_params: str
    dt: float
    real_time_factor: float
    publish_rate: float
    time_limit: float
    exit_on_finish: bool
    summary_path: str
    record: str
    tracker_sigma_pos: float
    tracker_sigma_vel: float
    seed: int
    wait_for_plan: float
    wait_for_live: bool
    goal_tolerance: float
    plan_max_age: float
    lockstep_period: float
    lockstep_timeout: float
    run_id: str
    traffic: str
    scene_period: float

    @property
    def as_fast_as_possible(self) -> bool:
        return self.real_time_factor <= 0

    @property
    def summary_file(self) -> Path | None:
        """Where the summary goes: ``summary_path``, else ``<record>/summary.json``, else None."""
        if self.summary_path:
            return Path(self.summary_path)
        if self.record:
            return Path(self.record) / 'summary.json'
        return None

    @property
    def goal_tolerance_m(self) -> float | None:
        """For :class:`usv_sim.simulation.Simulation`: None = its default."""
        return self.goal_tolerance if self.goal_tolerance > 0 else None

    @classmethod
    def defaults(cls) -> SimulatorConfig:
        return cls.from_values({})

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> SimulatorConfig:
        """Validate ``{name: value}`` (missing names take their defaults).

        Raises:
            ConfigError: an unknown name, a wrong type or a value out of range.
        """
        out = validate_values(PARAMETERS, values)
        if out['dt'] <= 0:
            raise ConfigError('dt', out['dt'], 'must be > 0 [s]')
        if out['time_limit'] <= 0:
            raise ConfigError('time_limit', out['time_limit'], 'must be > 0 [s]')
        if out['publish_rate'] * out['dt'] > 1.0 + 1e-9:
            raise ConfigError('publish_rate', out['publish_rate'],
                              f'must be at most 1/dt = {1.0 / out["dt"]:g} Hz (dt = '
                              f'{out["dt"]:g} s): messages are published between steps')
        if not out['scenario']:
            raise ConfigError('scenario', out['scenario'], 'must name a scenario YAML file')
        if out['traffic'] not in TRAFFIC_MODES:
            raise ConfigError('traffic', out['traffic'],
                              f'must be one of {", ".join(TRAFFIC_MODES)}')
        if out['record'] and Path(out['record']).exists():
            raise ConfigError('record', out['record'],
                              'already exists: the bag directory must be new')
        if out['record']:
            check_output_path('record', out['record'], directory=True)
        if out['summary_path']:
            check_output_path('summary_path', out['summary_path'], directory=False)
        return cls(**out)

    def to_values(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}
