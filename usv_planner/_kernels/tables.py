"""Tables the ants read: the 16 grid moves (direction, length class, turn angle), the move
codes of the ``progress`` heuristic, the speed heuristic and the viable (node, heading) states.
"""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py._jit import njit
from ..grid import DIRS, DIR_ANGLE, DIR_LEN
from .layout import A_ACCEL_J, A_FP, A_OBJ_W, A_POWER_W, A_PRIOR, A_SPEEDS, F_RES, F_STOP_DT

_DIRS = DIRS.copy()
_DIR_ANGLE = DIR_ANGLE.copy()
_DIR_LEN = DIR_LEN.copy()
#: Step-length class of each direction: 0 cardinal, 1 diagonal, 2 knight.
_DIR_CLASS = np.array([0 if d % 4 == 0 else (1 if d % 2 == 0 else 2) for d in range(16)],
                      dtype=np.int64)
#: |heading change| [deg] from direction d0 to d1, wrapped to [0, 180]: ``_TURN_DEG[d0, d1]``.
_TURN_DEG = np.array([[abs((math.degrees(DIR_ANGLE[j] - DIR_ANGLE[i]) + 180.0) % 360.0 - 180.0)
                       for j in range(16)] for i in range(16)])
#: One direction of each step-length class (every direction of a class has its _DIR_LEN).
_CLASS_DIR = np.array([0, 2, 1], dtype=np.int64)
assert all(_DIR_LEN[d] == _DIR_LEN[_CLASS_DIR[_DIR_CLASS[d]]] for d in range(16))
_TURN_SMALL = float(_TURN_DEG[1, 2])  # 18.43 degrees
_TURN_LARGE = float(_TURN_DEG[0, 1])  # 26.57 degrees

_RAD2DEG = 180.0 / math.pi


@njit
def move_codes(free_edge, offs, viable, log_move, codes, values, cap):
    """A code for every move ``s = node * 16 + d`` (``progress`` heuristic): ``codes[s]`` is 0
    when the edge is not free or leads to a state that cannot reach the goal
    (:func:`viable_states`), else 1 + the index in ``values`` of its log eta, ``log_move[s]``,
    among the distinct values of the moves (bit for bit). Returns their number, or 0
    (``codes`` all -1) when there are more than ``cap``.

    There are few (about 1,300 among 150,000 moves on workspace 1), so eta**beta of every move
    takes a few exp() per iteration instead of one per candidate, and one small code tells
    construct what free_edge and viable would. One pass, hashing the bits (open addressing
    in a table of at least 2 * cap slots): about 0.5 ms on workspace 1.
    """
    bits = log_move.view(np.int64)
    size = 16
    while size < 2 * cap:
        size *= 2
    mask = size - 1
    keys = np.empty(size, dtype=np.int64)
    slot = np.full(size, -1, dtype=np.int64)
    n = 0
    for s in range(bits.shape[0]):
        node = s // 16
        d = s % 16
        if not (free_edge[node, d] and viable[(node + offs[d]) * 16 + d]):
            codes[s] = 0
            continue
        b = bits[s]
        h = (b ^ (b >> 21) ^ (b >> 42)) & mask
        while slot[h] >= 0 and keys[h] != b:
            h = (h + 1) & mask
        if slot[h] < 0:
            if n == cap:
                codes[:] = -1
                return 0
            slot[h] = n
            keys[h] = b
            values[n] = log_move[s]
            n += 1
        codes[s] = slot[h] + 1
    return n


@njit
def speed_eta_pow(P, beta, sp_pow):
    """Speed heuristic ``prior[mo] * (1 / c)**beta`` for every (current mode, next mode, step
    length class), where ``c`` is what the step adds to the objective: energy (the mode's
    steady power over the step plus the energy of speeding up, eq. 4-9 and 17), time and, for
    a stop, the stop penalty (eq. 19-20). Classes: cardinal, diagonal, knight step."""
    speeds = P[A_SPEEDS]
    power_W = P[A_POWER_W]
    accel_J = P[A_ACCEL_J]
    obj_w = P[A_OBJ_W]
    prior = P[A_PRIOR]
    fp = P[A_FP]
    res = fp[F_RES]
    lens = (res, res * math.sqrt(2.0), res * math.sqrt(5.0))
    for cm in range(4):
        for mo in range(4):
            for lc in range(3):
                if mo == 0:
                    dt = fp[F_STOP_DT]
                    c = obj_w[5] * dt
                else:
                    dt = lens[lc] / speeds[mo]
                    c = 0.0
                c += obj_w[0] * (power_W[mo] * dt + accel_J[cm, mo]) + obj_w[1] * dt
                sp_pow[cm, mo, lc] = prior[mo] * (1.0 / c) ** beta if c > 0.0 else prior[mo]


@njit
def viable_states(free_edge, offs, goal_mask):
    """Which (node, heading) states can still reach the goal under the turn limit.

    State ``node * 16 + d`` is a USV at ``node`` having arrived with direction ``d``; it is
    viable when the goal region is reachable from it through free edges with at most one
    direction step per move, ignoring vessels (a backward breadth-first search from the goal
    states). Ants never move into a non-viable state, so static dead ends (a bay the turn
    limit cannot leave) cost no ants.
    """
    n_nodes = free_edge.shape[0]
    viable = np.zeros(n_nodes * 16, dtype=np.bool_)
    queue = np.empty(n_nodes * 16, dtype=np.int64)
    head = 0
    tail = 0
    for node in range(n_nodes):
        if goal_mask[node]:
            for d in range(16):
                viable[node * 16 + d] = True
                queue[tail] = node * 16 + d
                tail += 1
    while head < tail:
        s = queue[head]
        head += 1
        node = s // 16
        d1 = s % 16
        prev = node - offs[d1]
        if prev < 0 or prev >= n_nodes or not free_edge[prev, d1]:
            continue
        for dd in range(-1, 2):
            d0 = (d1 - dd) & 15
            p = prev * 16 + d0
            if not viable[p]:
                viable[p] = True
                queue[tail] = p
                tail += 1
    return viable
