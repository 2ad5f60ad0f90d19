"""colcon builds the package as ``ros2 run`` expects it (issue #4, item 5).

There is no ros2 CLI on PyPI, so this checks what ``ros2 run usv_planner <exe>`` relies on:
the ament index marker (found by ament_index_python once the generated setup script is
sourced) and executables under ``install/usv_planner/lib/usv_planner/``; then it runs
``simulator_node`` from there with ``--params-file``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # a colcon build of the package

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
EXECUTABLES = ('planner_node', 'simulator_node', 'usv_replay', 'usv_bench', 'usv_demo',
               'usv_bag_recover', 'usv_live')
IGNORE = shutil.ignore_patterns('.git', '.venv', 'build', 'install', 'log', 'out', '__pycache__',
                                '*.egg-info', '.pytest_cache', '.hypothesis', 'data')


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    colcon = BIN / 'colcon'
    if not colcon.exists():
        pytest.fail(f'colcon is not installed next to {sys.executable} (requirements.txt)')
    ws = tmp_path_factory.mktemp('colcon_ws')
    shutil.copytree(ROOT, ws / 'src' / 'usv_planner', ignore=IGNORE)
    env = dict(os.environ, PATH=f'{BIN}{os.pathsep}{os.environ.get("PATH", "")}')
    out = subprocess.run([str(colcon), 'build', '--base-paths', 'src'], cwd=ws, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    return ws


def sourced(ws: Path, command: str, env: dict) -> subprocess.CompletedProcess:
    """Run ``command`` in bash after sourcing the workspace's generated setup script."""
    env = dict(env, PATH=f'{BIN}{os.pathsep}{env.get("PATH", "")}')
    return subprocess.run(['bash', '-c', f'source {ws}/install/setup.sh && {command}'],
                          cwd=ws, env=env, capture_output=True, text=True, timeout=120)


def test_executables_installed_where_ros2_run_looks(workspace):
    lib = workspace / 'install' / 'usv_planner' / 'lib' / 'usv_planner'
    for exe in EXECUTABLES:
        path = lib / exe
        assert path.is_file(), f'{path} missing'
        assert os.access(path, os.X_OK), f'{path} not executable'


def test_ament_index_finds_the_package(workspace):
    out = sourced(workspace, 'python -c "from ament_index_python.packages import '
                  'get_package_share_directory as g; print(g(\'usv_planner\'))"', dict(os.environ))
    assert out.returncode == 0, out.stderr
    share = Path(out.stdout.strip())
    assert share == workspace / 'install' / 'usv_planner' / 'share' / 'usv_planner'
    for name in ('package.xml', 'config/workspace1.yaml', 'config/cybership2.yaml'):
        assert (share / name).is_file(), name


def test_installed_simulator_runs_with_params_file(workspace, ros_env, tmp_path):
    share = workspace / 'install' / 'usv_planner' / 'share' / 'usv_planner'
    summary = tmp_path / 'summary.json'
    params = tmp_path / 'params.yaml'
    params.write_text(
        'simulator_node:\n  ros__parameters:\n'
        f'    scenario: {share / "config" / "workspace1.yaml"}\n'
        '    real_time_factor: 0.0\n    time_limit: 3.0\n    exit_on_finish: true\n'
        f'    wait_for_plan: 0.0\n    summary_path: {summary}\n')
    exe = workspace / 'install' / 'usv_planner' / 'lib' / 'usv_planner' / 'simulator_node'
    out = sourced(workspace, f'{exe} --ros-args --params-file {params}', ros_env)
    assert out.returncode == 0, out.stdout + out.stderr
    data = json.loads(summary.read_text())
    assert data['travel_time_s'] >= 3.0 - 1e-6
    assert set(data) >= {'reached_goal', 'energy_J', 'sum_PiCi', 'min_distance_m'}
