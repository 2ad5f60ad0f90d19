"""Numba kernels of the optimizers, in rooms by concept; this package re-exports them all.

Private: kernels take only arrays, scalars and a tuple of the problem's arrays (``P``, built
by :func:`usv_planner.problem.Problem.kernel_args`); the typed wrappers in
:mod:`usv_planner.optimizers` validate input and allocate output.
:mod:`usv_planner.reference` mirrors the same rooms in pure Python, bit for bit.

* :mod:`.layout`: the argument tuple ``P`` by position, its ``I_*``/``F_*`` parameter indices,
  the colony's variants and construct's rules;
* :mod:`.streams`: the random streams: xorshift64*, one stream per ant and iteration (per
  particle and step) started from a counter-based hash of (seed, iteration, ant);
* :mod:`.tables`: move directions and turn angles, the move codes, the speed heuristic, the
  viable states;
* :mod:`.path`: a path's objective (:func:`evaluate`) and the geometry it needs;
* :mod:`.colony`: ant construction, local searches, deposit and evaporation, :func:`run_colony`;
* :mod:`.pso`: the PSO baseline, :func:`run_pso`.

Numba's cache (``cache=True``) keys a kernel on its own file only, so the project keys the
whole cache on its kernels' sources (:mod:`usv_interfaces_py._jit`): an edit of one of these
modules (or of ``cost.step_zone``, which they call) starts a fresh cache.
"""

# the cost vector's indices as the kernels use them (their home is usv_planner.cost)
from ..cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME,
                    C_VIOL, N_COST)
from .layout import (ACO, A_ACCEL_J, A_CLEAR, A_ETA_LS, A_FP, A_FREE_EDGE, A_GOAL_MASK, A_HDIST,
                     A_IP, A_LOG_ETA, A_LOG_MOVE, A_OBJ_W, A_OFFSETS, A_POWER_W, A_PRIOR, A_PX,
                     A_PY, A_SPEEDS, A_SZ_EDGE, A_SZ_NODE, A_TURN_J, A_VESSELS, A_VIABLE, A_ZONE_P,
                     CURVE_PATH, F_ALPHA, F_ALPHA_LS, F_BETA0, F_BETA1, F_BETA_LS, F_BLUE2, F_EVAP,
                     F_GOAL_X, F_GOAL_Y, F_GREEN2, F_PSO_C1, F_PSO_C2, F_PSO_W, F_Q, F_RES,
                     F_STOP_DT, F_TAU0, F_TAU_MIN, F_XMAX, F_XMIN, F_YMAX, F_YMIN, I_DEP_ROWS,
                     I_ELITIST, I_ESCAPE_OUT, I_HEUR, I_LS_VESSELS, I_MAX_STEPS, I_MAX_STOPS,
                     I_NBEST, I_NDEP, I_NQ, I_NX, I_NY, I_POP, I_PSO_K, I_START, I_START_DIR,
                     I_START_MODE, I_SUBSTEPS, I_TURN_SPACING, N_ARGS, N_FP, N_IP, OC, OUT_TETA,
                     RULE_ACO, RULE_CURVE, RULE_OUT_TETA)
from .streams import rng_int, rng_uniform, roulette, splitmix64, stream_start
from .tables import (_CLASS_DIR, _DIRS, _DIR_ANGLE, _DIR_CLASS, _DIR_LEN, _RAD2DEG, _TURN_DEG,
                     _TURN_LARGE, _TURN_SMALL, move_codes, speed_eta_pow, viable_states)
from .path import (_q_at, copy_rows, copy_vec, evaluate, finish_cost, start_row, step_leaves_red,
                   vessel_clearance)
from .colony import (build_ants, construct, curve_runs, deposit, evaporate, local_ants,
                     local_curve, local_out_teta, next_stamp, out_teta_p1, rank,
                     run_colony)
from .pso import _pso_decode, run_pso, trace_waypoints
