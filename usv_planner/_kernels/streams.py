"""The random stream of the kernels: xorshift64* (Marsaglia 2003, Vigna 2016), its state a
``uint64[1]`` array passed in, never global, so that :mod:`usv_planner.reference` reproduces it
exactly.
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
