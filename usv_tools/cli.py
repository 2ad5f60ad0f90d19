"""The command-line conventions of the tools (``usv_demo``, ``usv_bench``, ``usv_replay``,
``usv_bag_recover``): one line and exit code 2 for a bad argument, ``--version``, and
argument types that check their range before anything starts.

Every option's help names its unit and default (``%(default)s``); a type below raises
:class:`argparse.ArgumentTypeError` with the value and the accepted range, which
:class:`Parser` prints as ``PROG: error: argument --NAME: VALUE: why`` on one line.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path

__all__ = ['Parser', 'version', 'number', 'integer', 'writable_dir', 'writable_file',
           'port']


def version() -> str:
    """The installed package's version (``setup.py``), or the source tree's."""
    try:
        from importlib.metadata import version as _v
        return _v('usv_planner')
    except Exception:
        return '0.1.0'


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line on stderr and exit 2
    (``PROG: error: ...; see PROG --help``), with ``--version`` and defaults in the help."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault('formatter_class', argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        self.add_argument('--version', action='version',
                          version=f'%(prog)s {version()} (usv_planner)')

    def error(self, message: str):  # type: ignore[override]
        message = ' '.join(message.split())
        sys.stderr.write(f'{self.prog}: error: {message}; see {self.prog} --help\n')
        sys.exit(2)

    def fail(self, message: str):
        """A bad argument found after parsing (e.g. against a loaded file): one line, exit 2."""
        self.error(message)


def number(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
           allow_inf: bool = False, unit: str = '') -> Callable[[str], float]:
    """A float type: finite (``inf`` too if ``allow_inf``), in [lo, hi] (``lo`` excluded if
    ``lo_open``)."""
    rng = f'{"(" if lo_open else "["}{"-inf" if lo is None else f"{lo:g}"}, ' \
          f'{"inf" if hi is None else f"{hi:g}"}]' + (f' {unit}' if unit else '')

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not a number (expected {rng})') \
                from None
        if math.isnan(value) or (math.isinf(value) and not (allow_inf and value > 0)):
            raise argparse.ArgumentTypeError(f'{text}: must be a finite number in {rng}')
        if math.isinf(value):
            return value
        if lo is not None and (value < lo or (lo_open and value == lo)):
            raise argparse.ArgumentTypeError(f'{text}: out of range, must be in {rng}')
        if hi is not None and value > hi:
            raise argparse.ArgumentTypeError(f'{text}: out of range, must be in {rng}')
        return value

    parse.__name__ = 'number'
    return parse


def integer(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An int type in [lo, hi]; ``1e8`` or ``2.5`` are refused with the range."""
    rng = f'an integer in [{"-inf" if lo is None else lo}, {"inf" if hi is None else hi}]'

    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not {rng}') from None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f'{text}: out of range, must be {rng}')
        return value

    parse.__name__ = 'integer'
    return parse


def port(text: str) -> int:
    """A TCP port in [0, 65535] (0 = any free port)."""
    return integer(0, 65535)(text)


def _first_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def writable_dir(text: str) -> Path:
    """A directory that exists and is writable, or can be created: not a file, not under a
    file, not under a directory this user cannot write."""
    path = Path(text).expanduser()
    if not text:
        raise argparse.ArgumentTypeError('empty path')
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f'{text}: is a file, not a directory')
    base = _first_existing(path.absolute())
    if not base.is_dir():
        raise argparse.ArgumentTypeError(f'{text}: {base} is a file, so no directory can be '
                                         'made under it')
    if not os.access(base, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f'{text}: {base} is not writable')
    return path


def writable_file(text: str) -> Path:
    """A file path whose file can be written: not a directory, its directory writable or
    creatable."""
    path = Path(text).expanduser()
    if not text:
        raise argparse.ArgumentTypeError('empty path')
    if path.is_dir():
        raise argparse.ArgumentTypeError(f'{text}: is a directory, not a file')
    if path.exists():
        if not os.access(path, os.W_OK):
            raise argparse.ArgumentTypeError(f'{text}: is not writable')
        return path
    writable_dir(str(path.parent) if str(path.parent) else '.')
    return path


def existing_dir(text: str) -> Path:
    """A directory that exists."""
    path = Path(text).expanduser()
    if not path.exists():
        raise argparse.ArgumentTypeError(f'{text}: no such directory')
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f'{text}: is a file, not a directory')
    return path
