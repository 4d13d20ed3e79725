"""Benchmark: the whole reproduction (``snakemake -j2`` on config.yaml) from a fresh copy of the
workflow with a cold numba cache, and its per-rule breakdown from snakemake's benchmark files.

    .venv/bin/python benchmarks/pipeline.py                 # the full default config
    .venv/bin/python benchmarks/pipeline.py --config .test/config.yaml --warm

Target (issue 3): the full default run in at most 10 minutes on 2 cores, cache cold.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


def run(work: Path, jobs: int, config: str, env: dict[str, str], *extra: str) -> float:
    start = time.perf_counter()
    proc = subprocess.run([SNAKEMAKE, f"-j{jobs}", "--configfile", config, *extra], cwd=work, env=env,
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"snakemake failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return wall


def breakdown(work: Path) -> pd.DataFrame:
    rows = []
    for tsv in (work / "results" / "benchmarks").rglob("*.tsv"):
        rule = tsv.relative_to(work / "results" / "benchmarks").parts[0]
        df = pd.read_csv(tsv, sep="\t")
        rows.append({"rule": "report" if rule.endswith(".tsv") else rule, "s": float(df["s"].iloc[-1])})
    df = pd.DataFrame(rows)
    table = df.groupby("rule")["s"].agg(jobs="count", total="sum", mean="mean", max="max")
    return table.sort_values("total", ascending=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--warm", action="store_true", help="then rerun everything with the cache warm")
    ap.add_argument("--keep", action="store_true", help="keep the work directory")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bearstudy-bench-"))
    for name in ("Snakefile", "config.yaml", "workflow", ".test"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, work / name)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(work / "numba-cache")}  # cold: an empty cache
    cold = run(work, args.jobs, args.config, env)
    table = breakdown(work)
    n_jobs = int(table["jobs"].sum())
    print(f"config {args.config}, -j{args.jobs}, {os.cpu_count()} cores: {n_jobs} jobs")
    print(f"{'rule':<18}{'jobs':>6}{'total s':>10}{'mean s':>9}{'max s':>9}")
    for rule, row in table.iterrows():
        print(f"{rule:<18}{int(row.jobs):>6}{row.total:>10.1f}{row['mean']:>9.2f}{row['max']:>9.2f}")
    busy = float(table["total"].sum())
    print(f"total wall, numba cache cold: {cold:.1f} s ({cold / 60:.2f} min); job time summed "
          f"{busy:.1f} s = {busy / cold:.2f} x the wall (of {args.jobs} possible)")
    if args.warm:
        warm = run(work, args.jobs, args.config, env, "--forceall")
        print(f"total wall, numba cache warm (--forceall): {warm:.1f} s; cold/warm = {cold / warm:.2f}")
    if args.keep:
        print(f"kept {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
