"""The kernels' disk cache is keyed on every kernel source (usv_interfaces_py._jit): numba
alone keys a kernel on its own file, and a kernel calling an edited one in another file
loaded stale machine code."""

from __future__ import annotations

import os
from pathlib import Path

import numba
import pytest

from usv_interfaces_py import _jit


def _tree(root: Path, body: str) -> None:
    for pkg in _jit._PACKAGES:
        (root / pkg).mkdir(parents=True, exist_ok=True)
        (root / pkg / 'kern.py').write_text(f'from x import njit\n# {pkg}\n')
    (root / 'usv_planner' / 'cost.py').write_text(body)
    (root / 'usv_sim' / 'plain.py').write_text('x = 1\n')


def test_the_cache_key_follows_every_kernel_file_and_only_those(tmp_path):
    _tree(tmp_path, '@njit\ndef step_zone(): return 1\n')
    key = _jit.cache_key(tmp_path)
    assert len(key) == 12 and _jit.cache_key(tmp_path) == key  # stable
    (tmp_path / 'usv_sim' / 'plain.py').write_text('x = 2\n')  # no kernel in it
    assert _jit.cache_key(tmp_path) == key
    (tmp_path / 'usv_planner' / 'cost.py').write_text('@njit\ndef step_zone(): return 2\n')
    assert _jit.cache_key(tmp_path) != key  # a called kernel changed: a fresh cache


@pytest.mark.skipif(bool(os.environ.get('NUMBA_CACHE_DIR')), reason='NUMBA_CACHE_DIR is set')
def test_the_cache_lives_under_the_key_of_the_sources_in_use():
    root = Path(_jit.__file__).resolve().parent.parent
    assert Path(numba.config.CACHE_DIR) == root / '__pycache__' / f'numba-{_jit.cache_key(root)}'
