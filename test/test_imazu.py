"""config/imazu: Imazu's 22 standard encounters, as scripts/make_imazu.py writes them."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from usv_interfaces_py.colregs import GIVE_WAY, HEAD_ON, OVERTAKING, STAND_ON, classify, cpa
from usv_interfaces_py.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
FILES = sorted((ROOT / 'config' / 'imazu').glob('imazu_*.yaml'))


def test_the_files_are_what_the_script_writes():
    assert len(FILES) == 22
    subprocess.run([sys.executable, 'scripts/make_imazu.py', '--check'], cwd=ROOT, check=True)


@pytest.mark.parametrize('path', FILES, ids=lambda p: p.stem)
def test_every_vessel_is_on_a_collision_course(path):
    """Nobody altering course, each vessel's centre meets the USV's at t = 1500 s."""
    sc = load_scenario(path)
    x, y, yaw, u = sc.start
    for v in sc.vessels:
        t, d = cpa(x, y, u * math.cos(yaw), u * math.sin(yaw), v.x, v.y,
                   v.speed * math.cos(v.heading), v.speed * math.sin(v.heading))
        assert t == pytest.approx(1500.0, abs=1.0) and d < 1.0, (v.id, t, d)


@pytest.mark.parametrize('case, kind', [(1, HEAD_ON), (2, GIVE_WAY), (3, OVERTAKING),
                                        (4, STAND_ON)])
def test_the_single_vessel_cases_are_the_four_kinds(case, kind):
    sc = load_scenario(ROOT / 'config' / 'imazu' / f'imazu_{case:02d}.yaml')
    x, y, yaw, u = sc.start
    (v,) = sc.vessels
    assert classify(x, y, yaw, u, v.x, v.y, v.heading, v.speed) == kind
