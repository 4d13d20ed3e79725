"""Benchmark: the whole reproduction (``snakemake -j2`` on config.yaml) from a fresh copy of the
workflow with a cold numba cache, and its per-rule breakdown from snakemake's benchmark files;
then, for the simulate jobs, how much of each job's time is integration (``wall_time_integrate``
in its store against the job's benchmark file) and how much is outside it (process start,
imports, equilibrium start, observation, store writing).

    .venv/bin/python benchmarks/pipeline.py                 # the full default config
    .venv/bin/python benchmarks/pipeline.py --config .test/config.yaml --warm
    .venv/bin/python benchmarks/pipeline.py --target results/load_speed.zarr --warm-cache

Targets: the full default run in at most 45 minutes on 2 cores, cache cold (issue 13); at most
20 % of the simulate jobs' time outside integration over a study (issue 11).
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
    """One snakemake run; its progress lines ('12 of 226 steps (5%) done') go to stderr as they
    come, with the elapsed time, and its whole log to ``work/snakemake.log``."""
    start = time.perf_counter()
    log = work / "snakemake.log"
    with open(log, "w") as out:
        proc = subprocess.Popen([SNAKEMAKE, f"-j{jobs}", *extra, "--configfile", config], cwd=work, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for line in proc.stdout:
            out.write(line)
            if "steps (" in line and "done" in line:
                print(f"  [{time.perf_counter() - start:7.0f} s] {line.strip()}", file=sys.stderr, flush=True)
        rc = proc.wait()
    wall = time.perf_counter() - start
    if rc != 0:
        sys.exit(f"snakemake failed (exit {rc}):\n{log.read_text()[-3000:]}")
    return wall


def breakdown(work: Path) -> pd.DataFrame:
    rows = []
    for tsv in (work / "results" / "benchmarks").rglob("*.tsv"):
        parts = tsv.relative_to(work / "results" / "benchmarks").parts
        rule = "report" if parts[0].endswith(".tsv") else parts[0]
        if rule == "simulate":  # one line per study: the grids, the ablation and its follow-ups
            rule = f"simulate {parts[1]}"
        df = pd.read_csv(tsv, sep="\t")
        rows.append({"rule": rule, "s": float(df["s"].iloc[-1])})
    df = pd.DataFrame(rows)
    table = df.groupby("rule")["s"].agg(jobs="count", total="sum", mean="mean", max="max")
    return table.sort_values("total", ascending=False)


def integration_share(work: Path) -> pd.DataFrame:
    """Per simulate job: its benchmark wall (s) and the integration wall recorded in its store."""
    import zarr

    rows = []
    bench = work / "results" / "benchmarks" / "simulate"
    for tsv in bench.rglob("*.tsv"):
        study, case = tsv.parent.name, tsv.stem
        store = work / "results" / "runs" / study / f"{case}.zarr"
        if not store.exists():
            continue
        attrs = zarr.open_group(store, mode="r").attrs
        rows.append({"study": study, "case": case, "job": float(pd.read_csv(tsv, sep="\t")["s"].iloc[-1]),
                     "integrate": float(attrs.get("wall_time_integrate", float("nan"))),
                     "status": attrs.get("status", "?")})
    df = pd.DataFrame(rows)
    if not df.empty:
        df["outside"] = df["job"] - df["integrate"].fillna(0.0)
    return df


def print_share(df: pd.DataFrame) -> None:
    if df.empty:
        print("no simulate jobs with a store")
        return
    print(f"\n{'study':<14}{'jobs':>6}{'job s':>9}{'integrate s':>13}{'outside s':>11}{'outside %':>11}"
          f"{'outside/job s':>15}")
    for study, g in [*df.groupby("study"), ("all", df)]:
        job, integ = g["job"].sum(), g["integrate"].fillna(0.0).sum()
        print(f"{study:<14}{len(g):>6}{job:>9.1f}{integ:>13.1f}{job - integ:>11.1f}"
              f"{100 * (job - integ) / job:>10.0f}%{(job - integ) / len(g):>15.2f}")
    slow = df.sort_values("job", ascending=False).head(3)
    print("slowest jobs: " + "; ".join(f"{r.study}/{r.case} {r.job:.1f} s ({r.status})"
                                       for r in slow.itertuples()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--warm", action="store_true", help="then rerun everything with the cache warm")
    ap.add_argument("--keep", action="store_true", help="keep the work directory")
    ap.add_argument("--target", nargs="*", default=[], help="snakemake targets (default: all)")
    ap.add_argument("--warm-cache", action="store_true",
                    help="use the checkout's numba cache (the per-job shares of a warm machine)")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bearstudy-bench-"))
    for name in ("Snakefile", "config.yaml", "workflow", ".test"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, work / name)
    env = dict(os.environ)
    if not args.warm_cache:
        env["NUMBA_CACHE_DIR"] = str(work / "numba-cache")  # cold: an empty cache
    cold = run(work, args.jobs, args.config, env, *args.target)
    table = breakdown(work)
    n_jobs = int(table["jobs"].sum())
    print(f"config {args.config}, -j{args.jobs}, {os.cpu_count()} cores: {n_jobs} jobs")
    print(f"{'rule':<26}{'jobs':>6}{'total s':>10}{'mean s':>9}{'max s':>9}")
    for rule, row in table.iterrows():
        print(f"{rule:<26}{int(row.jobs):>6}{row.total:>10.1f}{row['mean']:>9.2f}{row['max']:>9.2f}")
    busy = float(table["total"].sum())
    cache = "warm" if args.warm_cache else "cold"
    print(f"total wall, numba cache {cache}: {cold:.1f} s ({cold / 60:.2f} min); job time summed "
          f"{busy:.1f} s = {busy / cold:.2f} x the wall (of {args.jobs} possible)")
    print_share(integration_share(work))
    if args.warm:
        warm = run(work, args.jobs, args.config, env, "--forceall", *args.target)
        print(f"total wall, numba cache warm (--forceall): {warm:.1f} s; cold/warm = {cold / warm:.2f}")
    if args.keep:
        print(f"kept {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
