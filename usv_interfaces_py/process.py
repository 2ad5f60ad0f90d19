"""Starting nodes as processes: the ``--ros-args`` command line for a parameter mapping."""

from __future__ import annotations

__all__ = ['ros_args']


def ros_args(params: dict[str, object]) -> list[str]:
    """``['--ros-args', '-p', 'name:=value', ...]``; booleans as ``true``/``false``."""
    out = ['--ros-args']
    for key, value in params.items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        out += ['-p', f'{key}:={value}']
    return out
