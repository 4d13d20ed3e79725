"""A run whose step collapses fails fast with the usual SimulationError; a run that is merely stiff
is not cut; Ctrl-C stops a run (issue 11, issue 12 item 4)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from bearstudy import Params, SimulationError, SolverSettings
from bearstudy import integrators as I
from bearstudy.simulate import integrate

#: far more attempts than a collapse check needs (2 windows), far fewer than the default budget
BUDGET = 40 * I.COLLAPSE_WINDOW


@pytest.mark.parametrize("params, settings", [
    # an absolute tolerance of 1e-30 drives h to ~4e-26 s at t ~ 0 (issue 12 item 4)
    (Params(), SolverSettings(duration=0.01, settle=0.0, atol_scale=1e-30, max_steps=BUDGET)),
    # the absolute pocket reading of Eqs 8/11 drives rollers with meganewtons
    (Params(pocket_angle="absolute"), SolverSettings(duration=1e-3, settle=0.0, initial="zero",
                                                     max_steps=BUDGET)),
], ids=["atol_scale_1e-30", "pocket_absolute"])
def test_a_collapsing_step_fails_fast_as_a_simulation_error(params, settings):
    with pytest.raises(SimulationError) as err:
        integrate(params, settings)
    e = err.value
    assert "the step collapsed" in str(e)  # not the spent budget
    assert 0 <= e.t < settings.duration and 0 < e.h < 1e-9
    assert e.components and all(isinstance(c, str) for c in e.components)
    assert e.partial is not None  # the samples before the fault, as for every fault


def test_the_floor_is_far_below_the_fastest_mode():
    _, _, stats = integrate(Params(), SolverSettings(duration=1e-4, settle=0.0, sample_rate=1e5))
    # 1e-3 of 1/|lambda|_max; |lambda|_max: the 124.6 kHz collective pocket mode (bearstudy.modes)
    period = 1 / 124.6e3
    assert stats["collapse_step"] == pytest.approx(I.COLLAPSE_FRACTION * period / (2 * np.pi), rel=0.02)


def test_a_stiff_run_with_small_steps_is_not_cut():
    # DOP853 held at 2e-9 s, just above the floor (1.28e-9 s), over three collapse windows
    floor = integrate(Params(), SolverSettings(duration=1e-4, settle=0.0, sample_rate=1e5))[2][
        "collapse_step"]
    h = 1.6 * floor
    settings = SolverSettings(duration=3.2 * I.COLLAPSE_WINDOW * h, settle=0.0, max_step=h,
                              sample_rate=1e6)
    times, states, stats = integrate(Params(), settings)
    assert stats["n_accepted"] > 3 * I.COLLAPSE_WINDOW
    assert np.all(np.isfinite(states))


def test_a_step_held_below_the_floor_on_purpose_is_not_cut():
    # max_step below the model's floor: the floor follows the cap (half of it)
    settings = SolverSettings(duration=2.5 * I.COLLAPSE_WINDOW * 5e-10, settle=0.0, max_step=5e-10,
                              sample_rate=1e6)
    times, states, stats = integrate(Params(), settings)
    assert stats["collapse_step"] == 2.5e-10 and stats["n_accepted"] > 2 * I.COLLAPSE_WINDOW


def test_rk4_at_a_small_fixed_step_is_never_cut():
    settings = SolverSettings(duration=2e-4, settle=0.0, method="rk4", h=2e-8, sample_rate=1e5)
    times, states, stats = integrate(Params(), settings)
    assert stats["n_accepted"] >= 10_000 and stats["collapse_step"] == 0.0


def test_runner_records_a_collapse_as_diverged():
    from bearstudy.plans import Case
    from bearstudy.runner import run_case

    case = Case(study="s", name="c", params={"pocket_angle": "absolute"}, coords={},
                solver={"duration": 1e-3, "settle": 0.0, "initial": "zero", "max_steps": BUDGET,
                        "sample_rate": 1e5},
                tolerate_divergence=True, description="")
    ds = run_case(case)
    assert ds.attrs["status"] == "diverged"
    assert "collapsed" in ds.attrs["failure"] and 0 <= ds.attrs["failure_time"] < 1e-3


_WATCHED_CLI = """
import sys
from bearstudy import integrators as I
_solve = I.solve
def solve(*args):
    if not getattr(solve, "seen", False):
        solve.seen = True
        print("integrating", flush=True)
    return _solve(*args)
I.solve = solve
from bearstudy.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The kernels and the solver compiled into Numba's cache by a short CLI run first: with a
    cold cache (a fresh clone) the first run compiles for minutes, and a Ctrl-C that lands during
    the compilation is only acted on once the integration starts."""
    out = tmp_path_factory.mktemp("warm") / "run.zarr"
    subprocess.run([sys.executable, "-m", "bearstudy", "simulate", "--duration", "0.001", "--settle", "0",
                    "--no-progress", "--out", str(out)], check=True, capture_output=True, timeout=1800)


# tiny steps: a budget that fits them (else the run is refused before it starts, issue 21)
@pytest.mark.parametrize("extra", [[], ["--max-step", "1e-9", "--max-steps", "10000000000000"]],
                         ids=["default", "tiny_steps"])
def test_ctrl_c_stops_a_run_with_exit_130_and_writes_nothing(tmp_path, extra, compiled):
    out = tmp_path / "run.zarr"
    # 1000 s at 2 kHz (the samples of 100 s at the default 20 kHz): an estimate far above the
    # 60 s that gets the line, on a machine 10x faster than ours too (the RHS got 3x cheaper)
    proc = subprocess.Popen([sys.executable, "-c", _WATCHED_CLI, "simulate", "--duration", "1000",
                             "--sample-rate", "2000", "--settle", "0", "--no-progress", "--out", str(out),
                             *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "integrating"
        time.sleep(0.5)
        os.kill(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=30)  # a 1000 s run: stopped, not finished
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    lines = stderr.strip().splitlines()
    assert lines[0].startswith("bearstudy: this run takes at least")  # the estimate, before the run
    assert len(lines) == 2 and "interrupted" in lines[1]
    assert not out.exists() and not list(tmp_path.iterdir())
