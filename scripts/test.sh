#!/usr/bin/env bash
# The README's test command: set up .venv (idempotent) and run the whole pytest suite.
#   scripts/test.sh          everything (what .ci/run calls)
#   scripts/test.sh --fast   no DDS, no long closed loop and no dask cluster of a test's
#                            own: pytest -m "not dds and not slow and not cluster", on two
#                            worker processes (pytest-xdist; without DDS the tests share
#                            nothing a second process could disturb)
# Other arguments go to pytest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
args=()
for a in "$@"; do
    if [[ "$a" == --fast ]]; then
        args+=(-m "not dds and not slow and not cluster" -n 2)
    else
        args+=("$a")
    fi
done
bash scripts/setup.sh
# bytecode caching on: without it every run recompiles the package and pytest rewrites every
# test module's asserts again (about 9 s of CPU per run; __pycache__ is ignored by git)
unset PYTHONDONTWRITEBYTECODE
exec .venv/bin/python -m pytest -q -p no:cacheprovider ${args[@]+"${args[@]}"}
