"""Slow, obvious, pure-Python reference of the optimizers' kernels
(:mod:`usv_planner._kernels`), in the same rooms (``streams``, ``tables``, ``path``,
``colony``, ``pso``); this package re-exports them.

Same algorithms, same random stream consumed in the same order, same floating-point formulas
and summation order, so that a run with the same seed and inputs gives the same best path and
the same objective bit for bit. ``plan(..., backend='python')`` calls :func:`run_colony` and
:func:`run_pso` here with exactly the kernels' signatures: the same arguments, the same output
arrays modified in place, the last row index of the best path returned.

Written for reading, not for speed: plain Python floats, ints and lists; numpy is only read on
the way in and written on the way out. A path is a :class:`Path` of four growing lists (node,
direction, speed mode, arrival time), row 0 being the start.

The paper: ACO (§4.1, eq. 1-3), the objective (§4.2-4.8, eq. 4-20), ACOLS Out Teta (§5.1,
eq. 21) and Curve Path (§5.2, eq. 22-23); SPEC §5 gives our readings where it is unclear.

Two points where "the same formula" needs care, because numba and CPython differ:

* ``math.hypot``: numba calls the C library's ``hypot``; CPython (3.8+) has its own
  algorithm, which differs in the last bit for about 0.6 % of arguments. :func:`hypot` here
  calls the C library's too.
* ``x ** 2``: numba multiplies (``x * x``); CPython calls ``pow(x, 2.0)``, which is not always
  the correctly rounded square. Squares are written ``x * x`` here.
"""

from .streams import Rng, _MASK64, roulette, splitmix64, stream
from .tables import (_ANGLE, _DXY, _LEN, _LEN_CLASS, _RAD2DEG, _TURN, _turn_deg, speed_eta_pow,
                     viable_states)
from .path import (Arrays, Path, _c_hypot, _pow, _q_at, _write_result, cost_vector, evaluate,
                   hypot, step_dt, step_leaves_red, step_zone, vessel_clearance)
from .colony import (_attraction, _deposit, _of, construct, curve_runs, local_curve,
                     local_out_teta, out_teta_p1, run_colony)
from .pso import run_pso, trace_waypoints

__all__ = ['Rng', 'stream', 'Path', 'run_colony', 'run_pso', 'construct', 'evaluate', 'step_zone',
           'local_out_teta', 'local_curve', 'curve_runs', 'out_teta_p1', 'trace_waypoints',
           'speed_eta_pow']
