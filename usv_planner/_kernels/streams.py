"""The kernels' random streams: xorshift64* (Marsaglia 2003, Vigna 2016), its state a
``uint64[1]`` array passed in, never global, so that :mod:`usv_planner.reference` reproduces it
exactly.

A run has a key (``usv_planner.optimizers.seed_state(seed)``); each ant of each iteration
(each PSO particle of each step) starts its own stream from a counter-based hash of (key,
iteration, ant), :func:`stream_start`, so that no ant's draws depend on another's and the
colony can build its ants in parallel with the same result on any number of threads.
"""

from __future__ import annotations

import numpy as np

from usv_interfaces_py._jit import njit

_U64_MASK_SHIFT_A = np.uint64(12)
_U64_MASK_SHIFT_B = np.uint64(25)
_U64_MASK_SHIFT_C = np.uint64(27)
_U64_MULT = np.uint64(0x2545F4914F6CDD1D)
_U64_11 = np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0


@njit
def rng_uniform(state):
    """Next uniform double in [0, 1) of the xorshift64* stream held in ``state[0]``."""
    x = state[0]
    x ^= x >> _U64_MASK_SHIFT_A
    x ^= x << _U64_MASK_SHIFT_B
    x ^= x >> _U64_MASK_SHIFT_C
    state[0] = x
    return float((x * _U64_MULT) >> _U64_11) * _INV_2_53


@njit
def rng_int(state, n):
    """Uniform integer in [0, n)."""
    k = int(rng_uniform(state) * n)
    return k if k < n else n - 1


@njit
def roulette(w, m, state):
    """Index drawn with probability w[i] / sum(w[:m]); -1 when every weight is zero."""
    total = 0.0
    for i in range(m):
        total += w[i]
    if not total > 0.0:
        return -1
    r = rng_uniform(state) * total
    acc = 0.0
    last = -1
    for i in range(m):
        if w[i] > 0.0:
            acc += w[i]
            last = i
            if r < acc:
                return i
    return last


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX_A = np.uint64(0xBF58476D1CE4E5B9)
_MIX_B = np.uint64(0x94D049BB133111EB)
_U64_30 = np.uint64(30)
_U64_27 = np.uint64(27)
_U64_31 = np.uint64(31)


@njit
def splitmix64(z):
    """One step of splitmix64 (Steele, Lea & Flood 2014): ``z + golden``, then the finaliser;
    ``z`` a uint64, arithmetic modulo 2**64."""
    z = z + _GOLDEN
    z = (z ^ (z >> _U64_30)) * _MIX_A
    z = (z ^ (z >> _U64_27)) * _MIX_B
    return z ^ (z >> _U64_31)


@njit
def stream_start(key, it, a, state):
    """Start stream (``it``, ``a``) of the run keyed ``key``: ``state[0]`` becomes the
    xorshift64* state ``splitmix64(splitmix64(key + it) + a)`` (never zero).

    Counter-based: every ant ``a`` of iteration ``it`` (every particle of a PSO step) draws
    from its own stream, a function of the run's key (``seed_state(seed)``), ``it`` and
    ``a`` only, so that the ants can be built in any order, on any number of threads, with
    the same result. ``it`` and ``a`` are non-negative integers."""
    z = splitmix64(splitmix64(key + np.uint64(it)) + np.uint64(a))
    state[0] = z if z != np.uint64(0) else _GOLDEN
