"""The code tree of another git revision, for before/after timings (``bench_speed.py``,
``bench_sim_step.py --baseline REV``).

    tree = baseline_tree('6e76fb4')            # that revision's files (a Path)
    out = run_in_tree(tree, CODE, 'arg', ...)   # python -c CODE there; its stdout

A revision is extracted once with ``git archive`` into ``<tmp>/usv_planner_baseline/<sha>``
(``--baseline-cache`` of the benches, or ``USV_BASELINE_CACHE``) and reused, numba cache
included; being a commit's files, it is frozen by construction (nothing of this tree leaks
in: :func:`run_in_tree` runs it with only that tree on ``PYTHONPATH``). The comparison is only
meaningful side by side, in one run on one machine.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

__all__ = ['ROOT', 'baseline_tree', 'resolve', 'run_in_tree']

ROOT = Path(__file__).resolve().parent.parent


def resolve(rev: str, *, repo: Path = ROOT) -> str:
    """The full commit hash of ``rev`` (a hash, tag, branch or ``HEAD~3``) in ``repo``."""
    res = subprocess.run(['git', 'rev-parse', '--verify', '--quiet', f'{rev}^{{commit}}'],
                         cwd=repo, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f'baseline {rev!r}: not a commit of {repo} (git rev-parse)')
    return res.stdout.strip()


def _cache_dir(cache: str | Path | None) -> Path:
    if cache is None:
        cache = os.environ.get('USV_BASELINE_CACHE') or \
            Path(tempfile.gettempdir()) / 'usv_planner_baseline'
    return Path(cache)


def baseline_tree(rev: str, *, repo: Path = ROOT, cache: str | Path | None = None) -> Path:
    """The files of revision ``rev`` of ``repo``, extracted on first use (see the module)."""
    sha = resolve(rev, repo=repo)
    out = _cache_dir(cache) / sha
    if (out / '.complete').exists():
        return out
    if out.exists():
        shutil.rmtree(out)  # an extraction that did not finish
    out.mkdir(parents=True)
    with tempfile.TemporaryFile() as tar:
        subprocess.run(['git', 'archive', '--format=tar', sha], cwd=repo, stdout=tar,
                       check=True)
        tar.seek(0)
        with tarfile.open(fileobj=tar) as archive:
            archive.extractall(out, filter='data')
    (out / '.complete').write_text(sha + '\n')
    return out


def run_in_tree(tree: Path, code: str, *args: str, timeout: float | None = None) -> str:
    """``python -c code args...`` with ``tree`` as the working directory and the only
    ``PYTHONPATH`` entry (its packages shadow this tree's); returns its stdout. A failure
    exits with its stderr."""
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    env['PYTHONPATH'] = str(tree)
    res = subprocess.run([sys.executable, '-c', code, *args], cwd=tree, env=env,
                         capture_output=True, text=True, timeout=timeout)
    if res.returncode != 0:
        raise SystemExit(f'running in {tree} failed (exit {res.returncode}):\n{res.stderr}')
    return res.stdout
