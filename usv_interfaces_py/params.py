"""One parameter layer for both nodes (STYLE: generate_parameter_library).

Each node lists its ROS parameters once, as a tuple of :class:`Param` (name, default — whose
type is the parameter's type —, description with the unit in brackets, inclusive range).
:func:`validate_values` checks a ``{name: value}`` mapping against such a table (unknown
names, types, finiteness, ranges) and :func:`declare_parameters` declares the table on an
rclpy node (read only, typed, with the range in the descriptor) and returns the validated
values; both raise :class:`ConfigError`, one line naming the parameter, the value and the
fix. Each node turns the values into its own frozen config object.

Imports no rclpy at module level (:func:`declare_parameters` imports it when called).
"""

from __future__ import annotations

import difflib
import signal
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .vessel import default_vessel_params_path

__all__ = ['ConfigError', 'Param', 'type_name', 'validate_values', 'declare_parameters',
           'init_rclpy', 'resolve_config_file']


class ConfigError(ValueError):
    """A parameter has a bad value; the message names the parameter, the value and the fix."""

    def __init__(self, name: str, value: Any, reason: str):
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f'parameter {name} = {value!r}: {reason}')


@dataclass(frozen=True)
class Param:
    """One ROS parameter: ``default`` fixes its type (bool, int, float or str); ``min`` and
    ``max`` are an inclusive range (numbers only; None = unbounded on that side)."""

    name: str
    default: Any
    description: str
    min: float | None = None
    max: float | None = None

    @property
    def range_text(self) -> str:
        lo = '-inf' if self.min is None else f'{self.min:g}'
        hi = 'inf' if self.max is None else f'{self.max:g}'
        return f'[{lo}, {hi}]'


def type_name(value: Any) -> str:
    """How a parameter's type is named in an error message."""
    return {bool: 'a bool (true/false)', int: 'an integer', float: 'a double (e.g. 1.0)',
            str: 'a string'}[type(value)]


def validate_values(table: Sequence[Param], values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` checked against ``table``; missing names take their defaults.

    An integer is accepted for a double. NaN is allowed only where it is the default (it
    means "unset" there, e.g. a goal coordinate); infinities never.

    Raises:
        ConfigError: an unknown name, a wrong type, a non-finite number or a value out of
            range.
    """
    by_name = {p.name: p for p in table}
    for name in values:
        if name not in by_name:
            raise ConfigError(name, values[name], 'unknown parameter (known: '
                              + ', '.join(p.name for p in table) + ')')
    out: dict[str, Any] = {}
    for p in table:
        v = values.get(p.name, p.default)
        kind = type(p.default)
        if kind is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if type(v) is not kind:
            raise ConfigError(p.name, v, f'must be {type_name(p.default)}')
        if kind is float and not math.isfinite(v):
            if not (math.isnan(v) and math.isnan(p.default)):
                raise ConfigError(p.name, v, 'must be finite')
        elif kind in (int, float) and (p.min is not None and v < p.min
                                       or p.max is not None and v > p.max):
            raise ConfigError(p.name, v, f'must be in {p.range_text}')
        out[p.name] = v
    return out


def declare_parameters(node, table: Sequence[Param], *, read_only: bool = True
                       ) -> dict[str, Any]:
    """Declare every parameter of ``table`` on the rclpy ``node`` (typed, with its
    description and range) and return the validated values (:func:`validate_values`).

    Raises:
        ConfigError: an override (``-p`` or ``--params-file``) has the wrong type or value, or
            names a parameter the node does not have (with the nearest known name).
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.parameter import Parameter

    overrides = getattr(node, '_parameter_overrides', {})
    values: dict[str, Any] = {}
    for p in table:
        ov = overrides.get(p.name)
        # `-p dt:=1` arrives as an integer: accept it for a double parameter
        if (ov is not None and isinstance(p.default, float)
                and ov.type_ == Parameter.Type.INTEGER):
            overrides[p.name] = Parameter(p.name, Parameter.Type.DOUBLE, float(ov.value))
        d = ParameterDescriptor(description=p.description, read_only=read_only)
        bounded = p.min is not None and p.max is not None
        if bounded and isinstance(p.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(p.min),
                                                         to_value=float(p.max))]
        elif bounded and isinstance(p.default, int) and not isinstance(p.default, bool):
            d.integer_range = [IntegerRange(from_value=int(p.min), to_value=int(p.max))]
        try:
            values[p.name] = node.declare_parameter(p.name, p.default, d).value
        except InvalidParameterTypeException:
            ov = overrides.get(p.name)
            raise ConfigError(p.name, None if ov is None else ov.value,
                              f'must be {type_name(p.default)}') from None
        except InvalidParameterValueException:
            ov = overrides.get(p.name)
            raise ConfigError(p.name, None if ov is None else ov.value,
                              f'must be in {p.range_text}') from None
    known = [p.name for p in table] + [n for n in node._parameters if n not in values]
    for name, ov in overrides.items():
        if name not in known:
            near = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
            hint = (f"did you mean '{near[0]}'?" if near else
                    'known: ' + ', '.join(p.name for p in table))
            raise ConfigError(name, ov.value, f'unknown parameter of {node.get_name()}; {hint}')
    return validate_values(table, values)


def init_rclpy(args: Sequence[str] | None) -> None:
    """``rclpy.init(args=args)``, with a params file that cannot be read or parsed (or other
    bad ``--ros-args``) turned into one line.

    Raises:
        ConfigError: naming the file and rcl's reason (without rcl's source locations).
    """
    import rclpy
    import yaml
    from rclpy._rclpy_pybind11 import RCLError

    import sys

    argv = list(sys.argv if args is None else args)
    for flag, path in zip(argv, argv[1:]):  # read each file first: rcl would log two lines
        if flag != '--params-file':
            continue
        try:
            data = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise ConfigError('--params-file', path, f'cannot be read: {exc.strerror}') from None
        except UnicodeDecodeError as exc:
            raise ConfigError('--params-file', path, f'is not a text (UTF-8) file: byte '
                              f'{exc.start} is 0x{exc.object[exc.start]:02x}') from None
        except yaml.YAMLError as exc:
            where = getattr(exc, 'problem_mark', None)
            at = f' (line {where.line + 1})' if where is not None else ''
            raise ConfigError('--params-file', path, f'is not YAML{at}: '
                              f'{getattr(exc, "problem", None) or exc}') from None
        if not isinstance(data, dict) or not all(
                isinstance(v, dict) and 'ros__parameters' in v for v in data.values()):
            raise ConfigError('--params-file', path, 'must map node names to '
                              "{ros__parameters: {name: value}} (see config/planner.yaml)")
    # SIGINT shuts the context down (rclpy's handler, installed by init, runs first and then
    # the Python one): a no-op Python handler, so that no KeyboardInterrupt lands in the
    # middle of a node's start-up (a bag opened but never closed); the nodes see the shutdown
    # on their context and stop (usv_interfaces_py.spin). SIGTERM never raises in Python.
    signal.signal(signal.SIGINT, _context_shuts_down)
    try:
        rclpy.init(args=args)
    except RCLError as exc:
        text = ' '.join(str(exc).split())
        text = re.sub(r',? at /\S+:\d+', '', text).replace('failed to initialize rcl: ', '')
        m = re.search(r"'--params-file ([^']*)'", text)
        if m:
            reason = text.split('Error:', 1)[-1].strip().rstrip('.') or text
            raise ConfigError('--params-file', m.group(1), f'cannot be read: {reason}') from None
        raise ConfigError('--ros-args', ' '.join(argv[1:]), text) from None


def _context_shuts_down(_signum, _frame) -> None:
    """The Python side of SIGINT in a node: nothing (rclpy's handler shut the context)."""


def resolve_config_file(name: str) -> Path:
    """A config file from a path, or from a bare file name looked up in ``./config``, the
    repository's ``config/`` and the installed ``share/usv_planner/config``.

    Raises:
        FileNotFoundError: naming where it looked.
    """
    p = Path(name).expanduser()
    if p.is_file() or p.parent != Path('.'):
        return p  # a path: load_scenario reports a missing file with its name
    return default_vessel_params_path(name)  # the same lookup as the vessel params


def check_output_path(name: str, path: str, *, directory: bool) -> None:
    """Refuse, before a run starts, an output ``path`` (parameter ``name``) the run could not
    write: a bag directory (``directory``) that exists, or a file that is a directory; a path
    under a file; a place without write permission.

    Raises:
        ConfigError: naming the parameter, the path and what to fix.
    """
    import tempfile

    p = Path(path).expanduser()
    if directory and p.exists():
        raise ConfigError(name, path, 'exists; choose a new bag directory')
    if not directory and p.is_dir():
        raise ConfigError(name, path, 'is a directory; name a file')
    if not directory and p.exists():
        try:
            with p.open('a'):
                pass
        except OSError as exc:
            raise ConfigError(name, path, f'is not writable ({exc.strerror})') from None
        return
    ancestor = p.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ConfigError(name, path, f'{ancestor} is a file, not a directory')
    try:  # what the run will do there: create an entry (permissions, read-only mounts, /proc)
        with tempfile.TemporaryFile(dir=ancestor):
            pass
    except OSError as exc:
        raise ConfigError(name, path, f'cannot be created in {ancestor} ({exc.strerror})') \
            from None
