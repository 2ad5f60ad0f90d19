"""bench/bench_scaling.py --quick: it runs, writes its figure and prints parseable slopes.

A smoke test only: no timing is checked (the machine is shared and the numbers are noisy).
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # runs bench_scaling.py --quick

ROOT = Path(__file__).resolve().parent.parent
SLOPE = re.compile(r'^slope\[(?P<name>[^\]]+)\] = (?P<value>\S+)$')
ABOVE_ZERO = re.compile(r'^above-0 slope\[(?P<name>[^\]]+)\] = (?P<value>\S+)$')
#: every curve prints at least one log-log slope
CURVES = {'grid', 'build', 'vessels', 'step_zone', 'population', 'path length', 'simulator'}


def test_quick_run_writes_the_figure_and_finite_slopes(tmp_path):
    fig = tmp_path / 'scaling.png'
    out = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_scaling.py'), '--quick',
                          '--out', str(fig)], cwd=tmp_path, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert fig.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'

    slopes = {}
    for line in out.stdout.splitlines():
        m = SLOPE.match(line)
        if m:
            slopes[m['name']] = float(m['value'])
    assert {name.split('/')[0] for name in slopes} == CURVES, sorted(slopes)
    assert all(math.isfinite(v) for v in slopes.values()), slopes
    assert 'grid/ACO' in slopes and 'vessels/ACO' in slopes and 'simulator/Simulation.step' in \
        slopes

    # the fits of the time above the 0-vessel time: numbers, or nan when an increment is
    # within the noise (documented in the bench)
    above = [ABOVE_ZERO.match(line) for line in out.stdout.splitlines()]
    above = {m['name']: float(m['value']) for m in above if m}
    assert {'vessels/ACO', 'simulator/Simulation.step'} <= set(above), sorted(above)
    # one table per curve
    for heading in ('## 1.', '## 1b.', '## 2.', '## 2b.', '## 3.', '## 4.', '## 5.', '## 5b.'):
        assert any(line.startswith(heading) for line in out.stdout.splitlines()), heading
