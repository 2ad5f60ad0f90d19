"""The kernels' argument tuple ``P`` (built by :meth:`usv_planner.problem.Problem.kernel_args`)
by position, its integer (``P[A_IP]``) and float (``P[A_FP]``) parameters by index, the
colony's variants and construct's transition rules.
"""

from __future__ import annotations

import numpy as np

# The kernels' argument tuple P (Problem.kernel_args), by position.
(A_FREE_EDGE, A_CLEAR, A_LOG_ETA, A_GOAL_MASK, A_VESSELS, A_ZONE_P, A_SPEEDS,
 A_POWER_W, A_ACCEL_J, A_OBJ_W, A_PRIOR, A_IP, A_FP, A_ETA_LS,
 A_HDIST, A_PX, A_PY, A_OFFSETS, A_LOG_MOVE, A_VIABLE, A_TURN_J, A_SZ_EDGE,
 A_SZ_NODE) = range(23)
N_ARGS = 23

# Integer parameters (P[A_IP]) and float parameters (P[A_FP]) layout.
I_NX, I_NY, I_START, I_START_DIR, I_START_MODE, I_MAX_STEPS, I_SUBSTEPS, I_MAX_STOPS, \
    I_POP, I_NDEP, I_NQ, I_NBEST, I_PSO_K, I_ELITIST, I_HEUR, I_TURN_SPACING, I_DEP_ROWS, \
    I_LS_VESSELS, I_ESCAPE_OUT = range(19)
N_IP = 19
F_XMIN, F_YMIN, F_RES, F_STOP_DT, F_ALPHA, F_BETA0, F_BETA1, F_EVAP, F_Q, F_TAU0, F_TAU_MIN, \
    F_ALPHA_LS, F_BETA_LS, F_BLUE2, F_GREEN2, F_GOAL_X, F_GOAL_Y, F_PSO_W, F_PSO_C1, \
    F_PSO_C2, F_XMAX, F_YMAX = range(22)
N_FP = 22

# Optimizer variants of run_colony.
ACO, OUT_TETA, CURVE_PATH, OC = 0, 1, 2, 3
# Transition rules of construct. A Python int passed as a constant makes numba compile the
# callee for that value: construct is compiled for RULE_ACO (the colony's hot path) and once
# for both local-search rules (numpy ints are typed int64, not as their value).
RULE_ACO, RULE_OUT_TETA, RULE_CURVE = 0, np.int64(1), np.int64(2)
