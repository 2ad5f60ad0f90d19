"""The grid moves' tables, the viable states and the speed heuristic in pure Python
(:mod:`usv_planner._kernels.tables`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._kernels.layout import F_RES, F_STOP_DT
from ..grid import DIRS, DIR_ANGLE, DIR_LEN

if TYPE_CHECKING:
    from .path import Arrays

_RAD2DEG = 180.0 / math.pi
#: (dx, dy) [cells], heading [rad] and length [cells] of the 16 grid moves (SPEC §5).
_DXY = [(int(dx), int(dy)) for dx, dy in DIRS]
_ANGLE = [float(a) for a in DIR_ANGLE]
_LEN = [float(v) for v in DIR_LEN]
#: Step-length class of each direction: 0 cardinal, 1 diagonal, 2 knight.
_LEN_CLASS = [0 if dx == 0 or dy == 0 else (1 if abs(dx) == abs(dy) else 2) for dx, dy in _DXY]


def _turn_deg(d0: int, d1: int) -> float:
    """|theta_1 - theta_0| [deg] between two grid directions, wrapped to [0, 180] (eq. 16)."""
    return abs((math.degrees(_ANGLE[d1] - _ANGLE[d0]) + 180.0) % 360.0 - 180.0)


_TURN = [[_turn_deg(i, j) for j in range(16)] for i in range(16)]


def viable_states(free_edge, offs, goal_mask) -> list[bool]:
    """Whether state ``node * 16 + d`` (at ``node``, arrived along direction ``d``) can reach
    the goal region through free edges under the yaw limit (each move's direction the
    previous one or an angular neighbour), vessels ignored. A fixed point: goal states are
    viable; a state is viable when one of its three allowed moves leads to a viable state.
    """
    free_edge = np.asarray(free_edge).tolist()
    offs = [int(o) for o in offs]
    goal = np.asarray(goal_mask).tolist()
    n = len(free_edge)
    viable = [bool(goal[s // 16]) for s in range(16 * n)]
    changed = True
    while changed:
        changed = False
        for s in range(16 * n):
            if viable[s]:
                continue
            node, d0 = divmod(s, 16)
            for dd in (-1, 0, 1):
                d = (d0 + dd) % 16
                if free_edge[node][d] and viable[(node + offs[d]) * 16 + d]:
                    viable[s] = changed = True
                    break
    return viable


def speed_eta_pow(pb: Arrays, beta: float) -> list:
    """Speed heuristic ``[current mode][next mode][length class]`` = prior * (1 / c) ** beta,
    c being what the step adds to the objective: weighted energy (steady power over the step
    plus the energy of the speed change), weighted time, and for a stop its penalty (eq. 19-20).
    Length classes: cardinal, diagonal, knight step (res, res sqrt 2, res sqrt 5)."""
    fp = pb.fp
    w = pb.obj_w
    res = fp[F_RES]
    lens = (res, res * math.sqrt(2.0), res * math.sqrt(5.0))
    table = [[[0.0] * 3 for _ in range(4)] for _ in range(4)]
    for cm in range(4):
        for mo in range(4):
            for lc in range(3):
                if mo == 0:
                    dt = fp[F_STOP_DT]
                    c = w[5] * dt
                else:
                    dt = lens[lc] / pb.speeds[mo]
                    c = 0.0
                c += w[0] * (pb.power_W[mo] * dt + pb.accel_J[cm][mo]) + w[1] * dt
                table[cm][mo][lc] = pb.prior[mo] * (1.0 / c) ** beta if c > 0.0 else pb.prior[mo]
    return table
