"""Shared fixtures: one run of the whole workflow on the tiny config (.test/config.yaml).

Under pytest-xdist (`bash run.sh test` runs `-n auto --dist loadgroup`), every test that uses
`tiny_run` goes to one worker (xdist group "tiny"), so that the workflow runs once per session
and the tests that run Snakemake in its directory run one after another, in file order."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
WORKFLOW_FILES = ("Snakefile", "config.yaml", "workflow", ".test", "notebooks")


def copy_workflow(dest: Path) -> Path:
    """A copy of the workflow in ``dest``, so that tests can run and edit it freely."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in WORKFLOW_FILES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dest / name)
    return dest


def snakemake(workdir: Path, *args: str, config: str = ".test/config.yaml", check: bool = True,
              timeout: float = 600) -> subprocess.CompletedProcess:
    cmd = [SNAKEMAKE, *args, "--configfile", config]  # --configfile takes every value after it
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONHASHSEED": "0"})
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the groups
def pytest_collection_modifyitems(config, items):
    for item in items:
        if "tiny_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("tiny"))


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """The workflow run end to end, at -j2, on the tiny config; returns its directory."""
    work = copy_workflow(tmp_path_factory.mktemp("workflow"))
    # ~3 min on 2 quiet cores; the limit (a hang, not a speed target) leaves room for a loaded
    # machine and the other xdist worker (600 s was seen exceeded at load 6)
    snakemake(work, "-j2", timeout=1500)
    return work
