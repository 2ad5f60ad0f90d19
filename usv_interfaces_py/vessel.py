"""CyberShip II vessel parameters: one typed, frozen object loaded from ``config/cybership2.yaml``.

Reference: Skjetne, Smogeli & Fossen (2004), Modeling, Identification, and Adaptive
Maneuvering of CyberShip II, MIC 25(1):3-27 (hydrodynamic and actuator coefficients, model
scale); the DC-drive constants are ours (full scale), documented in the YAML file.

The planner's energy estimate (:mod:`usv_sim.energy`) and the simulator
(:mod:`usv_sim.cybership2`) both read this one object, so they cannot disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

__all__ = ['VesselParams', 'load_vessel_params', 'default_vessel_params_path',
           'vessel_params_from_dict']


@dataclass(frozen=True)
class VesselParams:
    """CyberShip II coefficients (model scale, NED body axes) and full-scale drive constants.

    Units are given per field; see ``config/cybership2.yaml`` for sources and reasoning.
    """

    scale_lambda: float  # [-] Froude scale of the simulated ship
    # rigid body
    m: float  # [kg]
    Iz: float  # [kg m^2]
    xg: float  # [m]
    length: float  # [m]
    beam: float  # [m]
    # added mass
    X_udot: float  # [kg]
    Y_vdot: float  # [kg]
    Y_rdot: float  # [kg m]
    N_vdot: float  # [kg m]
    N_rdot: float  # [kg m^2]
    # damping
    X_u: float
    X_uu: float
    X_uuu: float
    Y_v: float
    Y_vv: float
    Y_rv: float
    Y_r: float
    Y_vr: float
    Y_rr: float
    N_v: float
    N_vv: float
    N_rv: float
    N_r: float
    N_vr: float
    N_rr: float
    # main propellers
    T_nn_fwd: float
    T_nu_fwd: float
    T_nn_rev: float
    T_nu_rev: float
    prop_x: float  # [m]
    prop_y: float  # [m]
    prop_diameter: float  # [m]
    slipstream_ku: float  # [-]
    rho_water: float  # [kg/m^3]
    kq_over_kt: float  # [-]
    # rudders
    L_d_fwd: float
    L_dd_fwd: float
    L_d_rev: float
    L_dd_rev: float
    rudder_x: float  # [m]
    rudder_y: float  # [m]
    # bow thruster
    T_bow: float
    bow_x: float  # [m]
    # actuator limits (model scale)
    n_max: float  # [rev/s]
    n_min: float  # [rev/s]
    n_rate_max: float  # [rev/s^2]
    delta_max_deg: float  # [deg]
    delta_rate_deg_s: float  # [deg/s]
    n_bow_max: float  # [rev/s]
    n_bow_rate_max: float  # [rev/s^2]
    # full-scale DC drive (eq. 4-9)
    motor_Ra: float  # [ohm]
    motor_Ke: float  # [V s/rad]
    motor_Kt: float  # [N m/A]
    motor_gear_ratio: float  # [-]
    n_motors: int  # [-]
    payload_power_W: float  # [W]

    @property
    def delta_max(self) -> float:
        """Rudder limit [rad]."""
        return math.radians(self.delta_max_deg)

    @property
    def delta_rate_max(self) -> float:
        """Rudder rate limit [rad/s] (model scale)."""
        return math.radians(self.delta_rate_deg_s)


_POSITIVE = {'scale_lambda', 'm', 'Iz', 'length', 'beam', 'prop_diameter', 'rho_water',
             'kq_over_kt', 'n_max', 'n_rate_max', 'delta_max_deg', 'delta_rate_deg_s',
             'n_bow_max', 'n_bow_rate_max', 'motor_Ra', 'motor_Ke', 'motor_Kt',
             'motor_gear_ratio', 'n_motors'}
_NON_NEGATIVE = {'payload_power_W', 'slipstream_ku', 'prop_y', 'rudder_y'}


def vessel_params_from_dict(data: Any, source: str | None = None) -> VesselParams:
    """Validate a parsed mapping and build :class:`VesselParams`.

    Raises:
        ValueError: naming the key and the value for unknown, missing, non-numeric,
            non-finite or out-of-range entries (and the file, when ``source`` is given).
    """
    where = f'{source}: ' if source else ''
    if not isinstance(data, dict):
        raise ValueError(f'{where}vessel parameters must be a mapping, got {data!r}')
    names = [f.name for f in fields(VesselParams)]
    for key in data:
        if key not in names:
            raise ValueError(f'{where}{key} = {data[key]!r}: unknown vessel parameter '
                             f'(known: {", ".join(names)})')
    out: dict[str, Any] = {}
    for name in names:
        if name not in data:
            raise ValueError(f'{where}{name}: missing vessel parameter')
        raw = data[name]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ValueError(f'{where}{name} = {raw!r}: must be a number')
        value = float(raw)
        if not math.isfinite(value):
            raise ValueError(f'{where}{name} = {raw!r}: must be finite')
        if name in _POSITIVE and value <= 0:
            raise ValueError(f'{where}{name} = {raw!r}: must be > 0')
        if name in _NON_NEGATIVE and value < 0:
            raise ValueError(f'{where}{name} = {raw!r}: must be >= 0')
        if name == 'n_motors':
            if value != int(value):
                raise ValueError(f'{where}{name} = {raw!r}: must be an integer')
            out[name] = int(value)
        else:
            out[name] = value
    if out['n_min'] >= 0:
        raise ValueError(f'{where}n_min = {out["n_min"]!r}: must be < 0 (reverse limit)')
    if out['m'] - out['X_udot'] <= 0 or out['m'] - out['Y_vdot'] <= 0:
        raise ValueError(f'{where}X_udot/Y_vdot = {out["X_udot"]}/{out["Y_vdot"]}: '
                         'the mass matrix must be positive definite')
    return VesselParams(**out)


def load_vessel_params(path: str | Path | None = None) -> VesselParams:
    """Read and validate a vessel-parameter YAML file (default: :func:`default_vessel_params_path`).

    Raises:
        ValueError: the file cannot be read or parsed, or a key is unknown, missing,
            non-finite or out of range (the message names the file, key and value).
    """
    p = Path(path) if path is not None else default_vessel_params_path()
    try:
        text = p.read_text()
    except OSError as exc:
        raise ValueError(f'{p}: cannot read vessel parameters ({exc.strerror})') from None
    except UnicodeDecodeError as exc:
        raise ValueError(f'{p}: vessel parameters are not a text (UTF-8) file (byte '
                         f'{exc.start})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'{p}: not valid YAML ({exc})'.replace('\n', ' ')) from None
    return vessel_params_from_dict(data, source=str(p))


def default_vessel_params_path(name: str = 'cybership2.yaml') -> Path:
    """Where ``config/<name>`` is: the repository's ``config/``, else the installed share dir.

    Raises:
        FileNotFoundError: naming every place looked in.
    """
    candidates = [Path.cwd() / 'config' / name,
                  Path(__file__).resolve().parent.parent / 'config' / name]
    try:  # installed with colcon/ament: <prefix>/share/usv_planner/config
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory('usv_planner')) / 'config' / name)
    except Exception:  # not installed, or ament_index_python absent
        pass
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(f'{name}: vessel parameter file not found (looked in '
                            f'{", ".join(str(c.parent) for c in candidates)})')
