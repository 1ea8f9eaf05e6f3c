#!/usr/bin/env bash
# Quick-start command 2: install what is missing, build, run the CI test suite
# (everything but the tests labelled `full`; `ctest -L full` runs those).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
export OPENBLAS_NUM_THREADS=1
cd build
ctest --output-on-failure -LE full "$@"
