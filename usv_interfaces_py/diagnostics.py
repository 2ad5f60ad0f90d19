"""Builders for ``diagnostic_msgs/DiagnosticArray`` (REP 107 style status reports)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from enum import IntEnum

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

__all__ = ['DiagnosticLevel', 'make_diagnostic_array', 'make_diagnostic_status']


class DiagnosticLevel(IntEnum):
    """``DiagnosticStatus.level`` values (the message stores them as one byte)."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


def _format_value(value: object) -> str:
    if isinstance(value, float):
        return repr(value)  # shortest round-tripping form
    return str(value)


def make_diagnostic_status(
    *,
    name: str,
    level: DiagnosticLevel | int | str,
    message: str,
    values: Mapping[str, object] | None = None,
    hardware_id: str = '',
) -> DiagnosticStatus:
    """One ``DiagnosticStatus``; ``level`` is a :class:`DiagnosticLevel`, int or 'OK'/'WARN'/...

    Values are stringified (floats with ``repr`` so they parse back exactly).
    """
    if isinstance(level, str):
        try:
            level = DiagnosticLevel[level.upper()]
        except KeyError:
            names = [lv.name for lv in DiagnosticLevel]
            msg = f'unknown diagnostic level {level!r}; use one of {names}'
            raise ValueError(msg) from None
    level = DiagnosticLevel(int(level))
    status = DiagnosticStatus()
    status.level = bytes([int(level)])
    status.name = name
    status.message = message
    status.hardware_id = hardware_id
    status.values = [
        KeyValue(key=str(k), value=_format_value(v)) for k, v in (values or {}).items()
    ]
    return status


def make_diagnostic_array(
    *,
    name: str,
    level: DiagnosticLevel | int | str,
    message: str,
    values: Mapping[str, object] | None = None,
    stamp: Time | None = None,
    hardware_id: str = '',
    extra: Iterable[DiagnosticStatus] = (),
) -> DiagnosticArray:
    """A ``DiagnosticArray`` holding one status (plus any ``extra`` ones)."""
    arr = DiagnosticArray()
    if stamp is not None:
        arr.header.stamp = stamp
    arr.status = [
        make_diagnostic_status(
            name=name, level=level, message=message, values=values, hardware_id=hardware_id
        ),
        *extra,
    ]
    return arr
