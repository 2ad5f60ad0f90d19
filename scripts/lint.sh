#!/usr/bin/env bash
# The lint step of .ci/run: ruff (pyflakes, pycodestyle; see pyproject.toml) over the tree and
# mypy (strict) over the contract, usv_interfaces_py. Needs .venv (scripts/setup.sh).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
.venv/bin/ruff check .
.venv/bin/mypy
