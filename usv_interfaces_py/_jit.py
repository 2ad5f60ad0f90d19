"""JIT flags, set in one place (STYLE: stumpy/pynndescent).

``cache=True`` writes compiled kernels next to the sources (``__pycache__``) so that a second
process starts planning without recompiling; ``fastmath`` stays off so that kernels and the
pure-Python reference compute the same floating-point results.
"""

from __future__ import annotations

import os

# OpenMP threads (numba's ``omp`` threading layer) that sleep at the end of a parallel loop
# instead of spinning: the colony opens one or two parallel loops per iteration, and on a
# machine shared with other processes (the simulator beside the planner) spinning threads
# wait for descheduled ones. Measured on 2 shared cores, load 14, ACO on workspace 1, 1,000
# iterations, 2 threads: 14.9 s spinning, 2.0 s sleeping (bench/bench_threads.py). Set
# OMP_WAIT_POLICY=ACTIVE to spin.
os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')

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


def njit_parallel(func: _F) -> _F:
    """:func:`njit` with ``parallel=True``, for a kernel with a ``numba.prange`` loop. Its
    threads are numba's: ``NUMBA_NUM_THREADS`` (read at import; the number of cores unless
    set) is the most, ``numba.set_num_threads(n)`` chooses how many of them a call uses."""
    return cast(_F, numba.njit(parallel=True, **JIT_OPTIONS)(func))
