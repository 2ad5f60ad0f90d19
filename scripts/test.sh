#!/usr/bin/env bash
# The README's test command: set up .venv (idempotent) and run the whole pytest suite on two
# worker processes (pytest-xdist, one per core; each worker reserves a ROS_DOMAIN_ID of its
# own in test/conftest.py, so the DDS tests of one never see the other's nodes).
#   scripts/test.sh          everything (what .ci/run calls)
#   scripts/test.sh --fast   no DDS, no long closed loop and no dask cluster of a test's
#                            own: pytest -m "not dds and not slow and not cluster"
#   scripts/test.sh -n 0     everything in one process
# Other arguments go to pytest (after -n 2, so a later -n wins).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
args=(-n 2 --dist worksteal)
for a in "$@"; do
    if [[ "$a" == --fast ]]; then
        args+=(-m "not dds and not slow and not cluster")
    else
        args+=("$a")
    fi
done
bash scripts/setup.sh
# bytecode caching on: without it every run recompiles the package and pytest rewrites every
# test module's asserts again (about 9 s of CPU per run; __pycache__ is ignored by git)
unset PYTHONDONTWRITEBYTECODE
exec .venv/bin/python -m pytest -q -p no:cacheprovider ${args[@]+"${args[@]}"}
