#!/usr/bin/env bash
# One entry point that sets up what it needs (a .venv beside this file) and runs a job.
#   bash run.sh test        lint + the test suite
#   bash run.sh reproduce   the paper's Sect 3 validation case (3000 r/min, 20 N, 1 g)
#   bash run.sh bench       the speed and convergence benchmarks
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.bearstudy-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[test]"
  touch "$stamp"
fi
job=${1:-test}
shift || true
case "$job" in
  test)
    .venv/bin/ruff check src tests benchmarks
    .venv/bin/python -m pytest "$@"
    ;;
  reproduce)
    mkdir -p results
    .venv/bin/bearstudy simulate --speed 3000 --load 20 --gravity 1 --duration 1.0 \
      --out results/validation.zarr "$@"
    ;;
  bench)
    .venv/bin/python benchmarks/speed.py "$@"
    .venv/bin/python benchmarks/convergence.py
    ;;
  *)
    echo "usage: bash run.sh [test|reproduce|bench] [args...]" >&2
    exit 2
    ;;
esac
