"""The kernels' random streams in pure Python (:mod:`usv_planner._kernels.streams`): xorshift64*,
one stream per ant and iteration (per PSO particle and step), started by :func:`stream`.
"""

from __future__ import annotations

_MASK64 = 0xFFFFFFFFFFFFFFFF


class Rng:
    """xorshift64* (Marsaglia 2003, Vigna 2016), the kernels' random stream, with 64-bit masks.

    ``uniform()`` gives ``(x * 0x2545F4914F6CDD1D mod 2**64) >> 11`` over 2**53, in [0, 1).
    """

    def __init__(self, state: int):
        self.x = int(state) & _MASK64

    def uniform(self) -> float:
        x = self.x
        x ^= x >> 12
        x ^= (x << 25) & _MASK64
        x ^= x >> 27
        self.x = x
        return float(((x * 0x2545F4914F6CDD1D) & _MASK64) >> 11) / 9007199254740992.0

    def integer(self, n: int) -> int:
        """Uniform integer in [0, n)."""
        return min(int(self.uniform() * n), n - 1)


def roulette(weights: list[float], rng: Rng) -> int:
    """Index i drawn with probability weights[i] / sum(weights) (the rule of eq. 3 and 21);
    -1 when every weight is zero. One uniform number is drawn unless all weights are zero."""
    total = 0.0
    for w in weights:
        total += w
    if not total > 0.0:
        return -1
    r = rng.uniform() * total
    acc = 0.0
    last = -1
    for i, w in enumerate(weights):
        if w > 0.0:
            acc += w
            last = i
            if r < acc:
                return i
    return last  # r == total after rounding


_GOLDEN = 0x9E3779B97F4A7C15


def splitmix64(z: int) -> int:
    """One step of splitmix64 (Steele, Lea & Flood 2014), modulo 2**64."""
    z = (z + _GOLDEN) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def stream(key: int, it: int, a: int) -> Rng:
    """Stream (``it``, ``a``) of the run keyed ``key``: ant ``a`` of iteration ``it`` (a PSO
    particle of step ``it``), xorshift64* from ``splitmix64(splitmix64(key + it) + a)``."""
    z = splitmix64((splitmix64((int(key) + it) & _MASK64) + a) & _MASK64)
    return Rng(z or _GOLDEN)
