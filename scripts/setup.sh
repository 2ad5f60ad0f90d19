#!/usr/bin/env bash
# Creates .venv (idempotent) and installs usv_planner with every pinned dependency.
# Needs only python3 (>= 3.11) and network access to PyPI.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.usv_requirements.sha
want="$(cat requirements.txt requirements-dev.txt setup.py | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -r requirements.txt -r requirements-dev.txt
  .venv/bin/python -m pip install --quiet --no-deps -e .
  echo "$want" > "$stamp"
fi
# compile every JIT kernel once (numba's cache; about a second when it is already there), so
# that the first plan of the README's first command does not pay it
.venv/bin/python scripts/warmup.py \
  || echo "usv_planner: JIT warm-up failed; the nodes will compile on first use" >&2
echo "usv_planner environment ready: $here/.venv" >&2
