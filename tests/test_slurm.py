"""The tiny workflow through profiles/slurm on a real SLURM: what each job asks for, every output,
the same arrays as a local -j2 run, and a cancelled cluster job (its SLURM log reported; a rerun
redoes only the cases it did not finish).

Runs wherever `sbatch` answers (CI brings up a single-node cluster with scripts/ci/slurm-up.sh);
skipped with the reason elsewhere."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, SNAKEMAKE, copy_workflow, snakemake

from bearstudy import open_result

PROFILE = ROOT / "profiles" / "slurm"
#: test-only settings: poll SLURM every second instead of after 40 s
FAST = ("--slurm-init-seconds-before-status-checks", "1", "--seconds-between-status-checks", "1")
#: the tiny workflow's 31 cases in two group jobs, one for each CPU of a 2-CPU test node
GROUPS = ("--group-components", "sims=16", "post=3")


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


def planned_jobs(proc) -> dict[str, int]:
    """rule -> count from the 'Job stats' table of a dry run."""
    text = proc.stdout + proc.stderr
    if "Nothing to be done" in text:
        return {}
    table = text.split("Job stats:")[1].split("\n\n")[0]
    return {p[0]: int(p[1]) for p in (line.split() for line in table.splitlines()[3:])
            if len(p) == 2 and p[1].isdigit() and p[0] != "total"}


def profile() -> dict:
    return yaml.safe_load((PROFILE / "config.yaml").read_text())


def stores(run: Path) -> list[str]:
    res = run / "results"
    return sorted(str(p.relative_to(res)) for p in [*res.glob("*.zarr"), *res.glob("runs/*/*.zarr")])


def output_files(run: Path) -> set[str]:
    res = run / "results"
    return {str(p.relative_to(res)) for p in res.rglob("*") if p.is_file() and "benchmarks" not in p.parts}


def assert_same_arrays(a, b, where: str):
    names = sorted({*a.data_vars, *a.coords})
    assert names == sorted({*b.data_vars, *b.coords}), where
    for name in names:
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, (where, name)
        if x.dtype.kind in "fciub":
            assert x.tobytes() == y.tobytes(), (where, name)
        else:
            assert np.array_equal(x, y), (where, name)


def sbatch_calls(text: str) -> list[dict]:
    """What each SLURM job asked for and ran, from the plugin's `sbatch call:` lines (--verbose)."""
    calls = []
    for line in text.splitlines():
        if "sbatch call:" not in line:
            continue
        opts, wrap = line.split("--wrap=", 1)
        targets = wrap.split("--target-jobs", 1)[1].split(" --", 1)[0]
        calls.append({
            "log": re.search(r"--output (\S+)", opts).group(1),
            "minutes": int(re.search(r" -t (\d+)", opts).group(1)),
            "mem_mb": int(re.search(r"--mem (\d+)", opts).group(1)),
            "cpus": int(re.search(r"--cpus-per-task=(\d+)", opts).group(1)),
            "rules": re.findall(r"'(\w+):", targets),
        })
    return calls


@pytest.fixture(scope="module")
def slurm_run(tmp_path_factory) -> tuple[Path, str]:
    """The tiny workflow run end to end through profiles/slurm; its directory and its output."""
    work = copy_workflow(tmp_path_factory.mktemp("slurm"))
    proc = snakemake(work, "--profile", str(PROFILE), *FAST, *GROUPS, "--verbose", timeout=900)
    return work, proc.stdout + proc.stderr


def test_every_job_asks_for_what_it_uses(slurm_run, tiny_run):
    _, log = slurm_run
    prof = profile()
    res, groups = prof["default-resources"], prof["groups"]
    components = dict(arg.split("=") for arg in GROUPS[1:])

    def runtime(rule):
        return prof["set-resources"].get(rule, {}).get("runtime", res["runtime"])

    calls = sbatch_calls(log)
    n_cases = len(list((tiny_run / "results" / "runs").glob("*/*.zarr")))
    assert sum(c["rules"].count("simulate_case") for c in calls) == n_cases
    assert len(calls) < n_cases
    for c in calls:
        group = {groups.get(rule) for rule in c["rules"]}
        assert len(group) == 1 and (len(c["rules"]) == 1 or None not in group), c
        # one CPU and one case's memory; a group's jobs run one after another, so their runtimes add up
        assert (c["cpus"], c["mem_mb"]) == (prof["cores"], res["mem_mb"]), c
        assert c["minutes"] == sum(runtime(rule) for rule in c["rules"]), c
        if "simulate_case" in c["rules"]:
            assert "/group_sims_" in c["log"] and len(c["rules"]) <= int(components["sims"]), c


def test_every_output_exists_with_the_arrays_of_a_local_run(slurm_run, tiny_run):
    work, _ = slurm_run
    assert output_files(work) == output_files(tiny_run)
    names = stores(tiny_run)
    assert stores(work) == names and len(names) > 30
    for name in names:
        ours, local = (open_result(run / "results" / name) for run in (work, tiny_run))
        assert_same_arrays(ours, local, name)


def test_cancelled_job_names_its_slurm_log_and_a_rerun_redoes_only_the_missing_cases(slurm_run, tmp_path):
    done, _ = slurm_run
    work = copy_workflow(tmp_path / "w")
    shutil.copytree(done / "results", work / "results")
    shutil.copytree(done / ".snakemake", work / ".snakemake",
                    ignore=shutil.ignore_patterns("locks", "log", "incomplete", "slurm_logs"))
    cases = sorted((work / "results" / "runs" / "gravity").glob("*.zarr"))
    for path in [*cases, work / "results" / "gravity.zarr"]:
        shutil.rmtree(path)
    out = work / "run.log"
    with out.open("w") as fh:
        run = subprocess.Popen([SNAKEMAKE, "--profile", str(PROFILE), *FAST,
                                "results/gravity.zarr", "--configfile", ".test/config.yaml"],
                               cwd=work, stdout=fh, stderr=subprocess.STDOUT, text=True)
        try:
            deadline = time.monotonic() + 240
            while sum(p.exists() for p in cases) < 2 and run.poll() is None and time.monotonic() < deadline:
                time.sleep(0.2)
            found = re.search(r"submitted with SLURM jobid (\d+)", out.read_text())
            assert found and run.poll() is None, out.read_text()
            subprocess.run(["scancel", found.group(1)], check=True)
            run.wait(timeout=120)
        finally:
            if run.poll() is None:
                run.kill()
    text = out.read_text()
    jobid = found.group(1)
    assert run.returncode != 0
    log = re.search(rf"log: (\S*slurm_logs/group_sims_simulate_case/{jobid}\.log)", text)
    assert log, text
    assert "CANCELLED" in Path(log.group(1)).read_text()
    kept = [p for p in cases if p.exists()]
    assert 2 <= len(kept) < len(cases)
    for path in kept:  # finished before the cancel: complete, and kept
        name = str(path.relative_to(work / "results"))
        assert_same_arrays(open_result(path), open_result(done / "results" / name), name)
    assert planned_jobs(snakemake(work, "-n", "results/gravity.zarr")) == {
        "simulate_case": len(cases) - len(kept), "aggregate_study": 1}
