"""The same input gives bitwise-identical data variables: across calls, CLI runs, and workflow
runs at -j1 and -j2."""

import subprocess
import sys

import numpy as np
from conftest import copy_workflow, snakemake

from bearstudy import open_result, simulate

SHORT = dict(duration=0.012, settle=0.002)


def assert_same_data(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name


def test_same_call_gives_same_bytes():
    assert_same_data(simulate(**SHORT), simulate(**SHORT))
    assert_same_data(simulate(variant="paper", **SHORT), simulate(variant="paper", **SHORT))


def test_two_cli_runs_give_same_bytes(tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}.zarr"
        subprocess.run([sys.executable, "-m", "bearstudy.cli", "simulate", "--duration", "0.01",
                        "--settle", "0.002", "--no-progress", "--out", str(out)], check=True,
                       capture_output=True)
        outs.append(open_result(out))
    assert_same_data(*outs)


def test_workflow_at_j1_gives_the_bytes_of_j2(tiny_run, tmp_path):
    work = copy_workflow(tmp_path / "j1")
    snakemake(work, "-j1", "results/gravity.zarr")
    assert_same_data(open_result(work / "results" / "gravity.zarr"),
                     open_result(tiny_run / "results" / "gravity.zarr"))
    for run in (work / "results" / "runs" / "gravity").glob("*.zarr"):
        assert_same_data(open_result(run), open_result(tiny_run / "results" / "runs" / "gravity" / run.name))
    assert np.isfinite(open_result(work / "results" / "gravity.zarr").ptp.sel(variant="consistent")).all()
