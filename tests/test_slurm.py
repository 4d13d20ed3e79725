"""The tiny workflow through profiles/slurm on a real SLURM: what each job asks for, every output,
and the same arrays as a local -j2 run (for a subset of the targets that has a job of every array
rule: TARGETS).

Runs wherever `sbatch` answers (CI brings up a single-node cluster with scripts/ci/slurm-up.sh);
skipped with the reason elsewhere."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, copy_workflow, snakemake

from bearstudy import open_result

PROFILE = ROOT / "profiles" / "slurm"
#: test-only settings: poll SLURM every second instead of after 40 s
FAST = ("--slurm-init-seconds-before-status-checks", "1", "--seconds-between-status-checks", "1")


def why_no_slurm() -> str | None:
    if shutil.which("sbatch") is None:
        return "no sbatch on PATH: no SLURM here (bash scripts/ci/slurm-up.sh brings up a single-node one)"
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        return "snakemake-executor-plugin-slurm is not installed (pip install -e '.[slurm]')"
    try:
        proc = subprocess.run(["sinfo", "-h", "-o", "%t"], capture_output=True, text=True, timeout=15)
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"sbatch is installed but sinfo does not answer ({err})"
    states = proc.stdout.split()
    if not any(s.rstrip("*~#").startswith(("idle", "mix", "alloc")) for s in states):
        said = proc.stdout.strip() or proc.stderr.strip()
        return f"sbatch is installed but no SLURM node is up (sinfo: {said})"
    return None


WHY = why_no_slurm()
pytestmark = pytest.mark.skipif(WHY is not None, reason=WHY or "")


def profile() -> dict:
    return yaml.safe_load((PROFILE / "config.yaml").read_text())


def stores(run: Path) -> list[str]:
    res = run / "results"
    return sorted(str(p.relative_to(res)) for p in [*res.glob("*.zarr"), *res.glob("runs/*/*.zarr")])


def case_stores(run: Path) -> dict[str, int]:
    """Every case store of a run and when it was written (its zarr.json, ns)."""
    res = run / "results"
    return {str(p.relative_to(run)): (p / "zarr.json").stat().st_mtime_ns
            for p in res.glob("runs/*/*.zarr")}


def output_files(run: Path) -> set[str]:
    res = run / "results"
    return {str(p.relative_to(res)) for p in res.rglob("*") if p.is_file() and "benchmarks" not in p.parts}


def assert_same_arrays(a, b, where: str):
    """Every array the same to the bit, but the wall-clock times of runs (ablation's wall_time)."""
    names = sorted({*a.data_vars, *a.coords})
    assert names == sorted({*b.data_vars, *b.coords}), where
    for name in names:
        if name == "wall_time" or "wall time" in a[name].attrs.get("long_name", ""):
            continue
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, (where, name)
        if x.dtype.kind in "fciub":
            assert x.tobytes() == y.tobytes(), (where, name)
        else:
            assert np.array_equal(x, y), (where, name)


def array_tasks(spec: str) -> int:
    """How many tasks `--array=1-37,40` names."""
    return sum(int(hi) - int(lo) + 1 if hi else 1
               for lo, hi in re.findall(r"(\d+)(?:-(\d+))?", spec.split("%")[0]))


def sbatch_calls(text: str) -> list[dict]:
    """What each SLURM job asked for, from the plugin's `sbatch call:` lines (--verbose)."""
    calls = []
    for line in text.splitlines():
        if "sbatch call:" not in line:
            continue
        opts = line.split("--wrap=")[0]
        array = re.search(r"--array[= ](\S+)", opts)
        calls.append({
            "rule": re.search(r"slurm_logs/rule_([^/]+)/", opts).group(1),
            "tasks": array_tasks(array.group(1)) if array else 1,
            "array": bool(array),
            "minutes": int(re.search(r" -t (\d+)", opts).group(1)),
            "mem_mb": int(re.search(r"--mem (\d+)", opts).group(1)),
            "cpus": int(re.search(r"--cpus-per-task=(\d+)", opts).group(1)),
        })
    return calls


#: what the SLURM run makes: a study of plain cases and its figure (simulate_case, aggregate_study,
#: plot_figure), the ablation's checkpoint and both of its follow-ups, and both ensembles: a job of
#: every array rule of the profile and of each kind of the others, in 31 of the tiny workflow's 88
#: jobs (each SLURM job starts a Snakemake of its own: the whole workflow took 730 s of CI's 23 min)
FIGURE = "fig6"  # of the gravity study
TARGETS = (f"results/figures/{FIGURE}.png", "results/resolution.zarr", "results/under_reading.zarr",
           "results/ensemble.zarr", "results/ensemble_under.zarr")
#: the studies those targets make: the figure's, the ablation that the follow-ups read, and each
STUDIES = ("gravity", "ablation", "resolution", "under_reading", "ensemble", "ensemble_under")


def of_the_targets(names) -> set[str]:
    """The paths (below results/) of the studies in STUDIES, and of FIGURE."""
    def owner(name: str) -> str:  # the study or figure a path is of, by where it lies
        parts = Path(name).parts
        parts = parts[1:] if parts[0] == "results" else parts  # case_stores' keys start there
        if parts[0] == "runs" or parts[:2] == ("logs", "simulate"):
            return parts[1] if parts[0] == "runs" else parts[2]
        if parts[0] == "logs":
            return parts[-1].split(".")[0]  # logs/aggregate/<study>.log, logs/figures/<fig>.log
        return parts[1 if parts[0] == "figures" else 0].split(".")[0]
    return {n for n in names if owner(n) in (*STUDIES, FIGURE)}


@pytest.fixture(scope="module")
def slurm_run(tmp_path_factory, tiny_run) -> tuple[Path, str]:
    """TARGETS of the tiny workflow run through profiles/slurm; its directory and output."""
    work = copy_workflow(tmp_path_factory.mktemp("slurm"))
    proc = snakemake(work, *TARGETS, "--profile", str(PROFILE), *FAST, "--verbose", timeout=1500)
    return work, proc.stdout + proc.stderr


def test_every_job_asks_for_what_it_uses(slurm_run, tiny_run):
    _, log = slurm_run
    prof = profile()
    res = prof["default-resources"]
    case_rules = prof["slurm-array-jobs"].replace(" ", "").split(",")

    def runtime(rule):
        return prof["set-resources"].get(rule, {}).get("runtime", res["runtime"])

    calls = sbatch_calls(log)
    cases = [c for c in calls if c["rule"] in case_rules]
    n_cases = len(case_stores(slurm_run[0]))
    assert n_cases == len(of_the_targets(case_stores(tiny_run))) > 20  # every case of the targets
    # the cases went as arrays, one task per case, at most two sbatch calls a rule (the cases that
    # are ready together go in one call): every array rule of the profile had cases here
    assert sum(c["tasks"] for c in cases) == n_cases
    assert {c["rule"] for c in cases} == set(case_rules)
    assert all(sum(c["rule"] == rule for c in cases) <= 2 for rule in case_rules)
    assert all(c["array"] for c in cases if c["tasks"] > 1) and any(c["tasks"] >= 6 for c in cases)
    assert {"aggregate_study", "plot_figure"} <= {c["rule"] for c in calls}
    for c in calls:
        # one CPU, the memory of one case (an array adds the plugin's small payload fudge), its runtime
        assert c["cpus"] == prof["cores"] == 1 and c["minutes"] == runtime(c["rule"]), c
        assert res["mem_mb"] <= c["mem_mb"] <= res["mem_mb"] + (16 if c["array"] else 0), c


def test_every_output_exists_with_the_arrays_of_a_local_run(slurm_run, tiny_run):
    work, _ = slurm_run
    assert output_files(work) == of_the_targets(output_files(tiny_run))
    names = stores(work)
    assert names == sorted(of_the_targets(stores(tiny_run))) and len(names) > 25
    assert any(n.startswith("runs/resolution/") for n in names) and "resolution.zarr" in names
    for name in names:
        ours, local = (open_result(run / "results" / name) for run in (work, tiny_run))
        assert_same_arrays(ours, local, name)


#: the test's failure: the case script in the test's copy raises for the case named in FAIL_CASE
INJECT = ('import os\n'
          'fail = open("FAIL_CASE").read().strip() if os.path.exists("FAIL_CASE") else None\n'
          'if fail and snakemake.output[0].endswith(fail):\n'
          '    raise RuntimeError("injected failure (tests/test_slurm.py)")\n')


def test_a_failed_case_names_its_slurm_log_and_a_rerun_redoes_only_the_missing(slurm_run, tiny_run,
                                                                              tmp_path):
    """One case fails on its node: Snakemake names the SLURM log (the real file is one folder up
    from the path the plugin 2.8 prints for an array task, README) and stops; the same command
    again redoes the missing cases only, with the arrays of a local run.  The test edits the case
    script of its copy, so Snakemake's code trigger is left out (it would redo every case)."""
    done, _ = slurm_run
    work = copy_workflow(tmp_path / "w")
    shutil.copytree(done / "results", work / "results")
    shutil.copytree(done / ".snakemake", work / ".snakemake",
                    ignore=shutil.ignore_patterns("locks", "log", "incomplete", "slurm_logs"))
    script = work / "workflow" / "scripts" / "simulate_case.py"
    script.write_text(INJECT + script.read_text())
    runs = work / "results" / "runs" / "gravity"
    fail, other = "consistent_gravity5.zarr", "paper_gravity1.zarr"
    for name in (fail, other):
        shutil.rmtree(runs / name)
    shutil.rmtree(work / "results" / "gravity.zarr")  # else Snakemake takes it as up to date
    (work / "FAIL_CASE").write_text(fail)
    kept = {p.name: p.stat().st_mtime_ns for p in runs.iterdir() if p.name not in (fail, other)}
    args = ("results/gravity.zarr", "--profile", str(PROFILE), *FAST, "--latency-wait", "3",
            "--rerun-triggers", "mtime", "params", "input")
    proc = snakemake(work, *args, check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "Error in rule simulate_case" in out, out[-3000:]
    logs = [p for p in (work / ".snakemake" / "slurm_logs" / "rule_simulate_case").glob("*.log")
            if "injected failure" in p.read_text(errors="replace")]
    assert len(logs) == 1, out[-3000:]
    named = re.findall(r"\S*slurm_logs/rule_simulate_case/\S+\.log", out)
    assert any(Path(n).name == logs[0].name for n in named), named  # the file the message names
    assert not (runs / fail).exists()
    (work / "FAIL_CASE").unlink()
    snakemake(work, *args)
    assert {p.name: p.stat().st_mtime_ns for p in runs.iterdir() if p.name in kept} == kept
    for name in (fail, other):
        local = tiny_run / "results" / "runs" / "gravity" / name
        assert_same_arrays(open_result(runs / name), open_result(local), name)
