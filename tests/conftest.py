"""Shared fixtures: one run of the whole workflow on the tiny config (.test/config.yaml).

Under pytest-xdist (`bash run.sh test` runs `-n auto --dist loadfile`) the workers share that
run: the first worker that needs it runs it, under a file lock in the session's common temporary
folder; the others wait for it and reuse it.  (xdist's `--dist loadgroup` would keep these tests
on one worker, but with pytest 9.2 it silently stops grouping: pytest-xdist issue 1386.)  The
tests that use it only read it or work on copies of it."""

from __future__ import annotations

import fcntl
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


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """The workflow run end to end, at -j2, on the tiny config; returns its directory (one run
    per session, shared by the xdist workers)."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the session's folder, above each worker's popen-gwN
    work, done, failed = root / "tiny_workflow", root / "tiny_workflow.done", root / "tiny_workflow.failed"
    with open(root / "tiny_workflow.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, also on an error
        if failed.exists():
            raise AssertionError(f"the tiny workflow failed in another worker:\n{failed.read_text()}")
        if not done.exists():
            try:
                copy_workflow(work)
                # ~3 min on 2 quiet cores; the limit (a hang, not a speed target) leaves room for
                # a loaded machine and the other xdist worker (600 s was seen exceeded at load 6)
                snakemake(work, "-j2", timeout=1500)
            except BaseException as err:
                failed.write_text(f"{type(err).__name__}: {err}")
                raise
            done.touch()
    return work
