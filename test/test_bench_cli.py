"""usv_bench: its outputs (results.json, table, figures) and its errors (exit 2, one line)."""

from __future__ import annotations

import contextlib
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from usv_tools.bench import main, parse_seeds
from usv_planner.grid import are_neighbours, nearest_direction
from usv_interfaces_py.scenario import SPEED_MODES

ROOT = Path(__file__).resolve().parent.parent
RUN_KEYS = {'algorithm', 'seed', 'iterations', 'backend', 'objective', 'energy_J',
            'travel_time_s', 'sum_PiCi', 'delta_teta', 'distance_m', 'runtime_s', 'feasible',
            'path'}


def test_parse_seeds():
    assert parse_seeds('0-3') == [0, 1, 2, 3]
    assert parse_seeds('1,4,7') == [1, 4, 7]
    assert parse_seeds('5') == [5]
    assert parse_seeds('0-1,9') == [0, 1, 9]


@pytest.fixture(scope='module')
def bench_run(tmp_path_factory):
    """The runs in this process (``--scheduler serial``: the same results in the same order
    as on the default LocalCluster, test_batch.py, without starting two worker processes)."""
    out = tmp_path_factory.mktemp('bench')
    rc = main(['--scenario', str(ROOT / 'config/workspace1.yaml'),
               '--algorithms', 'aco,pso,acols_oc',
               '--iterations', '20', '--seeds', '0-1', '--out', str(out),
               '--scheduler', 'serial'])
    return rc, out


def test_results_json(bench_run):
    rc, out = bench_run
    assert rc == 0
    data = json.loads((out / 'results.json').read_text())
    assert data['scenario'] == 'workspace1'
    assert data['lower_bound_m'] > 0
    assert len(data['runs']) == 6
    assert any(run['feasible'] for run in data['runs'])  # the checks below must see a path
    for run in data['runs']:
        assert RUN_KEYS <= set(run)
        assert run['iterations'] == 20 and run['backend'] == 'numba'
        if not run['feasible']:
            assert run['path'] == []
            continue
        path = run['path']
        assert all(len(row) == 5 for row in path)
        # t, x, y, heading, speed: times increase, speeds are modes, turn limit holds
        assert all(b[0] > a[0] for a, b in zip(path, path[1:]))
        assert all(row[4] in SPEED_MODES for row in path[1:])
        dirs = [nearest_direction(row[3]) for row in path]
        assert all(are_neighbours(a, b) for a, b in zip(dirs, dirs[1:]))
        assert run['distance_m'] >= data['lower_bound_m'] - 1e-6
        assert math.isclose(run['travel_time_s'], path[-1][0] - path[0][0], rel_tol=1e-9)


def test_figures_and_table(bench_run):
    _, out = bench_run
    for name in ('paths.png', 'convergence.png'):
        head = (out / name).read_bytes()[:8]
        assert head == b'\x89PNG\r\n\x1a\n', name
    table = (out / 'table.md').read_text()
    for label in ('ACO', 'PSO', 'ACOLS O/C', 'Distance ÷ lower bound', 'Feasible runs'):
        assert label in table


def _cli(*args):
    return subprocess.run([sys.executable, '-m', 'usv_tools.bench', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize('args, needle', [
    (['--algorithms', 'aco,foo'], "unknown algorithm 'foo'"),
    (['--seeds', '3-1'], 'is empty'),
    (['--seeds', 'x'], '--seeds'),
    (['--iterations', '0'], 'argument --iterations: 0: out of range'),
    (['--scenario', 'missing.yaml'], 'cannot be read'),
])
def test_errors_exit_2_with_one_line(args, needle, capsys):
    """main(argv) in this process (the console script's own runs: test_cli.py, and the bad
    scenario below as ``python -m usv_tools.bench``)."""
    with contextlib.chdir(ROOT):
        rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], err
    assert 'Traceback' not in err


def test_bad_scenario_value_names_the_field(tmp_path):
    text = (ROOT / 'config/workspace1.yaml').read_text().replace(
        '[3000.0, 4200.0, 400.0]', '[3000.0, 4200.0, -400.0]')
    assert '-400.0' in text  # the replace found island 1's line
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text)
    out = _cli('--scenario', str(bad), '--iterations', '1', '--out', str(tmp_path / 'o'))
    assert out.returncode == 2
    assert 'static_obstacles[1].radius' in out.stderr and '-400.0' in out.stderr
    assert 'Traceback' not in out.stderr
