"""The optimizers' names (no numba, no numpy): what a command line or a parameter table needs
to list or check an algorithm without loading the kernels. :mod:`usv_planner.optimizers`
re-exports them with the optimizers themselves."""

from __future__ import annotations

__all__ = ['ALGORITHMS', 'LABELS', 'BACKENDS']

#: Algorithm names, in the paper's order.
ALGORITHMS = ('aco', 'acols_out_teta', 'acols_curve_path', 'acols_oc', 'pso')
#: Their names in the paper's tables.
LABELS = {'aco': 'ACO', 'acols_out_teta': 'ACOLS Out Teta', 'acols_curve_path': 'ACOLS Curve Path',
          'acols_oc': 'ACOLS O/C', 'pso': 'PSO'}
#: The kernels' backends: numba or the pure-Python reference.
BACKENDS = ('numba', 'python')
