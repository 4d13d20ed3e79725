#!/usr/bin/env bash
# One entry point that sets up what it needs (a .venv beside this file) and runs a job.
#   bash run.sh reproduce   the paper's figures, tables and report: snakemake -j2 from config.yaml
#   bash run.sh test        lint + the test suite, the tiny workflow end to end included, on
#                           every core (pytest-xdist -n auto; `bash run.sh test -n 0` runs serially)
#   bash run.sh bench       the speed, convergence and pipeline benchmarks
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.bearstudy-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[test,workflow]"
  touch "$stamp"
fi
job=${1:-test}
shift || true
case "$job" in
  test)
    .venv/bin/ruff check src tests benchmarks workflow
    # Numba's cache filled once by a short run (a no-op when it is warm): in a fresh clone the
    # workers and the tiny workflow's first jobs would otherwise compile the same kernels at once
    warm=$(mktemp -d)
    .venv/bin/python -m bearstudy simulate --duration 0.001 --settle 0 --no-progress --out "$warm/run.zarr" >/dev/null
    rm -rf "$warm"
    # one worker per core, each test file on one worker (its module fixtures computed once); the
    # workers share one run of the tiny workflow (tests/conftest.py); the slowest tests listed
    .venv/bin/python -m pytest -n auto --dist loadfile --durations=25 "$@"
    ;;
  reproduce)
    PATH="$PWD/.venv/bin:$PATH" .venv/bin/snakemake -j"${JOBS:-2}" "$@"
    if [ $# -eq 0 ]; then  # the whole run: also Snakemake's browsable report
      PATH="$PWD/.venv/bin:$PATH" .venv/bin/snakemake --report results/report.html
    fi
    ;;
  bench)
    .venv/bin/python benchmarks/speed.py "$@"
    .venv/bin/python benchmarks/engineering.py
    .venv/bin/python benchmarks/damping.py
    .venv/bin/python benchmarks/imports.py
    .venv/bin/python benchmarks/convergence.py
    .venv/bin/python benchmarks/pipeline.py
    ;;
  *)
    echo "usage: bash run.sh [test|reproduce|bench] [args...]" >&2
    exit 2
    ;;
esac
