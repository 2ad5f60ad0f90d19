"""The numeric core runs in a plain Python session: no rclpy (STYLE rule 1).

Run in a subprocess so that ``sys.modules`` starts clean (pytest and other tests may have
imported rclpy already).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SCRIPT = textwrap.dedent('''
    import json, sys
    assert 'rclpy' not in sys.modules
    import numpy as np
    import usv_interfaces_py.scenario as scenario
    import usv_planner.problem as problem
    import usv_planner.optimizers as optimizers
    import usv_planner.cost, usv_planner.grid, usv_planner.reference
    import usv_sim
    import usv_sim.cybership2, usv_sim.energy, usv_sim.simulation

    sc = scenario.scenario_from_dict({
        'bounds': {'x_min': 0, 'x_max': 200, 'y_min': 0, 'y_max': 200},
        'grid_resolution': 10.0,
        'start': {'x': 10, 'y': 100, 'heading_deg': 0, 'speed': 5.0},
        'goal': {'x': 190, 'y': 100},
        'static_obstacles': [[100, 100, 20]],
        'vessels': [{'id': 1, 'x': 150, 'y': 10, 'heading_deg': 90, 'speed': 2.0,
                     'length': 20, 'beam': 5}],
        'optimizer': {'population': 6, 'n_q': 1, 'n_best': 2},
    })
    pr = problem.build_problem(sc)  # the energy table from usv_sim's vessel model
    results = {}
    for alg in ('aco', 'acols_oc', 'pso'):
        r = optimizers.plan(pr, alg, iterations=3, seed=1)
        results[alg] = bool(r.feasible)
    r = optimizers.plan(pr, 'aco', iterations=1, seed=1, backend='python')
    results['python'] = bool(r.feasible)
    ros = sorted(m for m in sys.modules
                 if m == 'rclpy' or m.startswith(('rclpy.', 'rosidl', 'rmw')))
    print(json.dumps({'results': results, 'ros_modules': ros}))
''')


def test_core_imports_and_plans_without_rclpy():
    proc = subprocess.run([sys.executable, '-c', SCRIPT], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out['ros_modules'] == []
    assert out['results']['aco'] and out['results']['acols_oc']
    assert set(out['results']) == {'aco', 'acols_oc', 'pso', 'python'}
