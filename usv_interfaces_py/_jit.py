"""JIT flags, set in one place (STYLE: stumpy/pynndescent).

``cache=True`` writes compiled kernels next to the sources (``__pycache__``) so that a second
process starts planning without recompiling; ``fastmath`` stays off so that kernels and the
pure-Python reference compute the same floating-point results.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

JIT_OPTIONS: dict[str, Any] = {'cache': True, 'nogil': True, 'fastmath': False,
                               'error_model': 'numpy'}

_F = TypeVar('_F', bound=Callable[..., Any])


def njit(func: _F) -> _F:
    """``numba.njit`` with the project's flags."""
    return cast(_F, numba.njit(**JIT_OPTIONS)(func))


def njit_inner(func: _F) -> _F:
    """:func:`njit` for a kernel that only other kernels call: no CPython wrapper is compiled
    for it, which shortens the cold start. Never call one from Python: there is no wrapper
    to check the arguments, and the interpreter crashes (SIGSEGV; bench_scaling did)."""
    options: dict[str, Any] = {'no_cpython_wrapper': True, **JIT_OPTIONS}
    return cast(_F, numba.njit(**options)(func))

