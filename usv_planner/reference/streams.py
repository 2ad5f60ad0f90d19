"""The kernels' random stream in pure Python (:mod:`usv_planner._kernels.streams`).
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
