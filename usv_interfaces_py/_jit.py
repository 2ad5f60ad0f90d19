"""JIT flags, set in one place (STYLE: stumpy/pynndescent).

``cache=True`` writes compiled kernels to disk so that a second process starts planning
without recompiling; ``fastmath`` stays off so that kernels and the pure-Python reference
compute the same floating-point results.

**Where.** Numba invalidates a cached kernel when *its own* source file changes, not when a
kernel it calls, defined in another file, does (numba's "Notes on Caching": "changes in
symbols defined in another file are not recognised"): after an edit of ``cost.step_zone``,
the colony kernels kept running the old one from their cache. So, unless ``NUMBA_CACHE_DIR``
is set, the cache lives in ``__pycache__/numba-<hash>`` beside the packages, the hash taken
over every source file of the three packages that compiles kernels (:func:`cache_key`): any
edit of a kernel's file, or of one it calls, starts a fresh cache. Where that directory
cannot be written (a read-only install), numba falls back to its own places.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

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

#: the packages whose kernels share one cache (:func:`cache_key`)
_PACKAGES = ('usv_interfaces_py', 'usv_planner', 'usv_sim')


def cache_key(root: Path | None = None) -> str:
    """12 hex digits of a SHA-1 over the path and contents of every ``.py`` file under the
    packages of :data:`_PACKAGES` in ``root`` (default: the directory holding them) that
    mentions ``njit``, in sorted order."""
    root = Path(__file__).resolve().parent.parent if root is None else Path(root)
    h = hashlib.sha1()
    for pkg in _PACKAGES:
        for path in sorted((root / pkg).rglob('*.py')):
            data = path.read_bytes()
            if b'njit' in data:
                h.update(str(path.relative_to(root)).encode() + b'\0' + data)
    return h.hexdigest()[:12]


if not os.environ.get('NUMBA_CACHE_DIR'):
    _root = Path(__file__).resolve().parent.parent
    numba.config.CACHE_DIR = str(  # type: ignore[attr-defined]  # set from the env at import
        _root / '__pycache__' / f'numba-{cache_key(_root)}')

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
