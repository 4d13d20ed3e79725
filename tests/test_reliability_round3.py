"""Issue 21 (reliability, round 3): what a user put inside a result survives its replacement, the
validity envelope, Ctrl-C during the write, runs certain to fail refused before they start, and
the inputs that reached "internal error".  docs/reliability.md lists each class and its test."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import bearstudy
from bearstudy import ParameterError, Params, SolverSettings, open_result, simulate, write_result
from bearstudy import validity as V
from bearstudy.cli import main
from bearstudy.io import OutputError, ResultError, atomic_path, is_figure

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["--duration", "0.004", "--settle", "0.002", "--no-progress"]


@pytest.fixture(scope="module")
def run():
    return simulate(duration=0.004, settle=0.002)


@pytest.fixture()
def store(run, tmp_path):
    return write_result(run, tmp_path / "r.zarr")


def _cli(capsys, *args: str) -> tuple[int, list[str]]:
    rc = main(list(args))
    return rc, capsys.readouterr().err.strip().splitlines()


def _tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() if p.is_file() else b""
            for p in sorted(root.rglob("*"))}


# ------------------------------------------------------------------ 1. results inside results
def test_a_result_holding_a_users_file_is_never_replaced(run, store, tmp_path, capsys):
    (store / "NOTES.md").write_text("my notes")
    before = _tree(tmp_path)
    with pytest.raises(OutputError, match=r"holds what it did not write \(NOTES.md\)"):
        write_result(run, store)
    rc, err = _cli(capsys, "simulate", *SHORT, "--out", str(store))
    assert rc == 2 and len(err) == 1 and "NOTES.md" in err[0] and "refusing to replace" in err[0]
    assert _tree(tmp_path) == before  # nothing touched, nothing left beside it


def test_a_result_is_never_written_inside_another(run, store, tmp_path, capsys):
    before = _tree(tmp_path)
    rc, err = _cli(capsys, "simulate", *SHORT, "--out", str(store / "sub.zarr"))
    assert rc == 2 and len(err) == 1 and f"inside the bearstudy result {store}" in err[0]
    with pytest.raises(OutputError, match="is inside the bearstudy result"):
        write_result(run, store / "deeper" / "sub.zarr")
    assert _tree(tmp_path) == before
    # a nested store put there by hand (a copy): the outer one is then not all ours
    shutil.copytree(store, tmp_path / "copy.zarr")
    shutil.move(tmp_path / "copy.zarr", store / "sub.zarr")
    with pytest.raises(OutputError, match=r"sub.zarr/"):
        write_result(run, store)
    assert open_result(store / "sub.zarr").sizes["time"] == run.sizes["time"]


def test_what_a_result_may_hold_besides_its_manifest(run, store):
    (store / ".snakemake_timestamp").write_text("")  # Snakemake's marker in a directory() output
    assert bearstudy.io.foreign_contents(store) == []
    write_result(run, store)  # replaced: every file is ours
    os.symlink("/etc/hostname", store / "link")
    assert bearstudy.io.foreign_contents(store) == ["link"]


def test_a_file_writer_never_replaces_a_users_file_or_folder(tmp_path, store):
    mine = tmp_path / "modes.csv"
    mine.write_text("my data\n")
    with pytest.raises(OutputError, match="was not written by bearstudy"):
        with atomic_path(mine, ours=bearstudy.modes.is_mode_table) as tmp:
            tmp.write_text("x")
    assert mine.read_text() == "my data\n" and sorted(os.listdir(tmp_path)) == ["modes.csv", "r.zarr"]
    with pytest.raises(OutputError, match=f"{tmp_path}/folder: exists and is a folder"):
        (tmp_path / "folder").mkdir()
        with atomic_path(tmp_path / "folder") as tmp:
            tmp.write_text("x")
    with pytest.raises(OutputError, match="inside the bearstudy result"):
        with atomic_path(store / "fig.png") as tmp:
            tmp.write_text("x")


def test_figures_replace_only_figures_of_ours(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bearstudy import plots

    path = tmp_path / "fig.png"
    plots.save(plt.figure(), path)
    assert is_figure(path)
    plots.save(plt.figure(), path)  # ours: replaced
    other = tmp_path / "photo.png"
    plt.figure().savefig(other)  # a user's PNG (matplotlib's own Software tag)
    before = other.read_bytes()
    assert not is_figure(other)
    with pytest.raises(OutputError, match="was not written by bearstudy"):
        plots.save(plt.figure(), other)
    assert other.read_bytes() == before


# ------------------------------------------------------------------ 2. validity envelope
def test_hertz_half_width_against_harris_steel_formula():
    """Harris & Kotzalas (2007), Sect 6.5, steel: b = 3.35e-3 (Q / (l Sigma rho))^1/2 [mm; N, mm]."""
    Q, length, R = 1000.0, 6.48e-3, 2.79e-3
    harris_mm = 3.35e-3 * math.sqrt(Q / (length * 1e3 * (1.0 / (R * 1e3))))
    assert V.half_width(Q, R, length) * 1e3 == pytest.approx(harris_mm, rel=5e-3)
    b = V.half_width(Q, R, length)  # Johnson 1985, Eq 4.43: p0 = 2 Q / (pi b l) = (Q E* / (pi R l))^1/2
    assert 2 * Q / (math.pi * b * length) == pytest.approx(math.sqrt(Q * V.e_star() / (math.pi * R * length)))


def test_each_bound_on_a_run_pushed_past_it(run):
    P = Params()
    assert V.check(run, P) == [] and run.attrs["validity"] == "ok"
    assert json.loads(run.attrs["validity_violations"]) == []
    far = run.copy(deep=True)
    far["displacement"] = far["displacement"] * 0 + 1e-3
    [v] = V.check(far, P)
    assert (v.bound, v.severity) == ("displacement", "fail") and v.limit == pytest.approx(P.r_r / 10)
    loaded = run.copy(deep=True)
    loaded["P_i"] = loaded["P_i"] * 0 + 3e4  # 30 kN on each roller: a Hertz pressure of 7.8 GPa
    bounds = {v.bound: v.severity for v in V.check(loaded, P)}
    assert bounds == {"half_width_radius": "warn", "contact_pressure": "warn"}
    crushed = run.copy(deep=True)
    crushed["P_o"] = crushed["P_o"] * 0 + 1e6
    assert "half_width_length" in {v.bound for v in V.check(crushed, P)}
    sliding = run.copy(deep=True)
    sliding["spin_speed"] = sliding["spin_speed"] * 0  # rollers held still against turning races
    [v] = V.check(sliding, P)
    assert v.bound == "slip" and v.value > 1


def test_a_huge_load_is_not_a_result(tmp_path, capsys):
    out = tmp_path / "r.zarr"
    rc, err = _cli(capsys, "simulate", *SHORT, "--load", "1e6", "--out", str(out))
    assert rc == 1 and len(err) == 1, err
    assert "outside the model's validity (displacement)" in err[0] and "nothing was written" in err[0]
    assert not out.exists() and os.listdir(tmp_path) == []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = simulate(load=1e6, duration=0.004, settle=0.002)
    said = [str(w.message) for w in caught if w.category is V.ValidityWarning]
    assert said[0].startswith("outside the model's validity (displacement, fail)") and len(said) == 4
    assert ds.attrs["validity"] == "invalid"
    [first, *_] = json.loads(ds.attrs["validity_violations"])
    assert first["bound"] == "displacement" and first["time"] >= 0.002 and first["value"] > 0.01


def test_a_warning_bound_keeps_the_run(tmp_path, capsys):
    """A stiff pedestal under 40 kN: the rings hardly move (no kinematic bound), but the contacts
    are pressed past ISO 76's 4 GPa: exit 0, the store is written and flagged."""
    out = tmp_path / "r.zarr"
    rc, err = _cli(capsys, "simulate", *SHORT, "--load", "4e4", "--set", "k=1e10", "--load-mode",
                   "constant", "--out", str(out))
    assert rc == 0, err
    assert err and all(e.startswith("bearstudy: warning: outside the model's validity") for e in err)
    ds = open_result(out)
    assert ds.attrs["validity"] == "warning"
    assert {v.bound for v in V.violations_of(ds)} >= {"contact_pressure"}
    main(["show", str(out)])
    assert "validity: warning" in capsys.readouterr().out


def test_a_defect_needs_contact_damping(tmp_path, capsys):
    with pytest.raises(ParameterError, match="contact_damping > 0"):
        simulate(defect="outer", defect_width=1e-3, defect_depth=5e-6, duration=0.004, settle=0.002)
    rc, err = _cli(capsys, "simulate", "--speed", "3000", "--load", "200", "--load-mode", "constant",
                   "--duration", "1.2", "--settle", "0.2", "--set", "defect=outer", "--set",
                   "defect_angle=4.712389", "--set", "defect_width=1e-3", "--set", "defect_depth=5e-6",
                   "--out", str(tmp_path / "d.zarr"))
    assert rc == 2 and len(err) == 1 and "engineering" in err[0]


# ------------------------------------------------------------------ 3. Ctrl-C during the write
WRITER = """
import sys
import bearstudy.simulate
from bearstudy import open_result
ds = open_result(sys.argv[1])
S = sys.modules["bearstudy.simulate"]  # the module (the package's attribute is the function)
S.simulate = lambda *a, **k: ds  # the CLI as it is, with a finished run: only the write is left
from bearstudy.cli import main
sys.exit(main(["simulate", "--no-progress", "--out", sys.argv[2]]))
"""


@pytest.fixture(scope="module")
def big_store(tmp_path_factory):
    """A run of 20000 samples (15 MB: a write of a few seconds)."""
    ds = simulate(duration=0.012, settle=0.002, sample_rate=2e6)
    return write_result(ds, tmp_path_factory.mktemp("big") / "big.zarr")


@pytest.mark.parametrize("delay", [0.0, 0.3, 1.0, 2.0])
def test_ctrl_c_during_the_write(big_store, tmp_path, delay):
    out = tmp_path / "out.zarr"
    previous = None
    if delay == 0.3:  # a previous result at the path stays whole
        shutil.copytree(big_store, out)
        previous = _tree(out)
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(big_store), str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not list(tmp_path.glob(".out.zarr.tmp-*")) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)  # the temporary appears: the write has begun
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert "Task was destroyed" not in stderr and "Event loop is closed" not in stderr, stderr
    assert "Traceback" not in stderr
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary
    if proc.returncode in (0, -signal.SIGINT) and "wrote" in stdout:
        # the write was done before the signal came (at exit, Python's own handler is gone)
        assert open_result(out).sizes["time"] == 20000
        return
    lines = stderr.strip().splitlines()
    assert proc.returncode == 130 and len(lines) == 1 and lines[0].startswith("bearstudy: interrupted")
    if "nothing was written" in lines[0]:  # held back until zarr's writes were done, then dropped
        assert lines[0].startswith(f"bearstudy: interrupted (Ctrl-C) while writing {out}")
        assert (_tree(out) == previous) if previous else not out.exists()
    else:  # Ctrl-C during the final renames: the new result is in place
        assert "was written" in lines[0] and open_result(out).sizes["time"] == 20000


def test_ctrl_c_after_the_write_says_the_result_is_in_place(store, tmp_path, capsys, monkeypatch):
    """The window the subprocess test above hits only now and then (CI, stop 26): the signal comes
    after write_result's deferral has ended, at the command's last bytecodes.  The line must then
    say that the result is in place, not "nothing was written"."""
    import bearstudy.cli as C

    ds = open_result(store)
    monkeypatch.setattr(sys.modules["bearstudy.simulate"], "simulate", lambda *a, **k: ds)
    real = C._simulate

    def late_ctrl_c(args):
        real(args)
        raise KeyboardInterrupt  # as Python's own handler raises it, at `return 0`

    monkeypatch.setattr(C, "_simulate", late_ctrl_c)
    out = tmp_path / "late.zarr"
    rc, err = _cli(capsys, "simulate", "--no-progress", "--out", str(out))
    assert rc == 130 and err == [f"bearstudy: interrupted (Ctrl-C) after {out} was written"]
    assert open_result(out).sizes["time"] == ds.sizes["time"]
    monkeypatch.setattr(C, "_simulate", lambda args: (_ for _ in ()).throw(KeyboardInterrupt))
    rc, err = _cli(capsys, "simulate", "--no-progress", "--out", str(tmp_path / "never.zarr"))
    assert rc == 130 and err == ["bearstudy: interrupted (Ctrl-C): nothing was written"]  # cleared


# ------------------------------------------------------------------ 4. runs certain to fail
@pytest.mark.parametrize("args, named", [
    (["--max-step", "1e-12"], "max_step = 1e-12 s"),
    (["--method", "rk4", "--h", "1e-12"], "h = 1e-12 s (method 'rk4')"),
])
def test_a_run_that_cannot_fit_its_step_budget_is_refused(tmp_path, capsys, args, named):
    rc, err = _cli(capsys, "simulate", "--no-progress", *args, "--out", str(tmp_path / "r.zarr"))
    assert rc == 2 and len(err) == 1 and "max_steps = 200000000" in err[0] and named in err[0]
    assert "1e+12 steps" in err[0] and os.listdir(tmp_path) == []


def test_a_long_run_is_announced(capsys):
    from bearstudy.cli import _announce_long_run
    from bearstudy.simulate import estimate_wall_time, least_steps

    settings = SolverSettings(method="rk4", h=1e-9, duration=0.5, settle=0.4, max_steps=10**9)
    assert least_steps(Params(), settings)[0] == pytest.approx(5e8)
    seconds = estimate_wall_time(Params(), settings)
    assert seconds > 60  # 2e9 RHS calls, each more than 30 ns
    _announce_long_run(Params(), settings, estimate_wall_time)
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("bearstudy: this run takes at least ")
    _announce_long_run(Params(), SolverSettings(duration=0.01, settle=0.0), estimate_wall_time)
    assert capsys.readouterr().err == ""  # a short run: no line


# ------------------------------------------------------------------ 5. no internal error
def test_inputs_that_reached_internal_error(tmp_path, capsys, store):
    out = str(tmp_path / "x.zarr")
    rc, err = _cli(capsys, "simulate", "--no-progress", "--max-steps", "1e30", "--out", out)
    assert rc == 2 and len(err) == 1 and "max_steps = 1e+30 is invalid" in err[0]
    with pytest.raises(ParameterError, match="max_steps = 1180591620717411303424 is invalid"):
        SolverSettings(max_steps=2**70)
    rc, err = _cli(capsys, "simulate", "--no-progress", "--set", "rho=1e-300", "--out", out)
    assert rc == 2 and len(err) == 1 and err[0].startswith("bearstudy: error: rho = 1e-300 is invalid")
    assert "allowed is rho >= " in err[0]
    rc, err = _cli(capsys, "modes", "--csv", ".")
    assert rc == 2 and len(err) == 1 and "'.' is invalid as an output path" in err[0]
    meta = json.loads((store / "zarr.json").read_text())
    entry = next(iter(meta["attributes"]["bearstudy_manifest"]))
    meta["attributes"]["bearstudy_manifest"][entry] = "garbage"
    (store / "zarr.json").write_text(json.dumps(meta))
    rc, err = _cli(capsys, "show", str(store))
    assert rc == 2 and len(err) == 1 and f"manifest entry for {entry} is 'garbage'" in err[0]
    with pytest.raises(ResultError, match="not \\[size, CRC-32\\]"):
        open_result(store)


def test_tiny_masses_fail_before_any_warning(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "bearstudy", "simulate", "--no-progress", "--set",
                           "m_in=1e-300", "--out", str(tmp_path / "r.zarr")], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith("bearstudy: error: m_in = 1e-300 is invalid")


# ------------------------------------------------------------------ 6. smaller
def test_a_store_without_its_manifest_is_corrupt(store, capsys):
    meta = json.loads((store / "zarr.json").read_text())
    del meta["attributes"]["bearstudy_manifest"]
    (store / "zarr.json").write_text(json.dumps(meta))
    (store / "ax_o" / "c" / "0").unlink()
    rc, err = _cli(capsys, "show", str(store))
    assert rc == 2 and len(err) == 1 and "its manifest" in err[0] and "is missing" in err[0]


def test_modes_csv_names_its_target_and_keeps_a_users_file(tmp_path, capsys):
    mine = tmp_path / "mine.csv"
    mine.write_text("a,b\n1,2\n")
    rc, err = _cli(capsys, "modes", "--csv", str(mine))
    assert rc == 2 and len(err) == 1 and f"{mine}: exists and was not written by bearstudy" in err[0]
    assert mine.read_text() == "a,b\n1,2\n"
    (tmp_path / "dir.csv").mkdir()
    rc, err = _cli(capsys, "modes", "--csv", str(tmp_path / "dir.csv"))
    assert rc == 2 and len(err) == 1 and f"{tmp_path}/dir.csv: exists and is a folder" in err[0]
    assert ".tmp-" not in err[0]
    ours = tmp_path / "modes.csv"
    assert _cli(capsys, "modes", "--csv", str(ours))[0] == 0
    assert bearstudy.modes.is_mode_table(ours)
    assert _cli(capsys, "modes", "--csv", str(ours))[0] == 0  # ours: replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.csv", "mine.csv", "modes.csv"]


@pytest.mark.parametrize("args, message", [
    (["--load-mode", "unbalance"], "load_mode = 'unbalance' is invalid with unbalance = 0"),
    (["--method", "dp54", "--h", "1e-3"], "--h 1e-3 is invalid with --method dp54"),
    (["--speed", "1000", "--set", "speed=2000"], "speed is also given as --speed 1000.0"),
    (["--set", "load=1", "--set", "load=2"], "load is given twice"),
])
def test_options_that_were_silently_ignored(tmp_path, capsys, args, message):
    rc, err = _cli(capsys, "simulate", *SHORT, *args, "--out", str(tmp_path / "r.zarr"))
    assert rc == 2 and len(err) == 1 and message in err[0]
    assert os.listdir(tmp_path) == []


def test_the_api_refuses_an_unused_step():
    with pytest.raises(ParameterError, match="h = 0.001 s is invalid with method 'dp54'"):
        simulate(method="dp54", h=1e-3, duration=0.004, settle=0.002)


def test_config_typo_and_empty_grid_give_one_line(tmp_path):
    from bearstudy import plans

    schema = ROOT / "workflow" / "schemas" / "config.schema.yaml"
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    plans.check_schema(config, schema)
    with pytest.raises(plans.ConfigError, match=r"^solverr is unknown; did you mean 'solver'\?$"):
        plans.check_schema({**config, "solverr": {"duration": 1}}, schema)
    with pytest.raises(plans.ConfigError, match=r"^variants: 'paper' is not of type 'array'$"):
        plans.check_schema({**config, "variants": "paper"}, schema)
    user = tmp_path / "mine.yaml"
    user.write_text("studies:\n  gravity:\n    grid: {}\n")
    with pytest.raises(plans.ConfigError, match=r"studies.gravity.grid = \{\} in .*mine.yaml is invalid"):
        plans.check_overrides([str(user)])
    user.write_text("studies:\n  gravity:\n    grid: {gravity: [1]}\n  validation: {grid: {}}\n")
    plans.check_overrides([str(user)])  # a grid given, or the validation study's empty one


def test_readme_python_version_is_pyprojects():
    required = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    said = re.findall(r"Python >= (\d+\.\d+)", (ROOT / "README.md").read_text())
    assert said and set(said) == {required.removeprefix(">=")}


def test_bearstudy_modes_is_the_function_the_readme_calls():
    import bearstudy.modes as module

    assert "bearstudy.modes(" in (ROOT / "README.md").read_text()
    table = bearstudy.modes(speed=3000.0)
    assert list(table.columns[:3]) == ["frequency", "growth_rate", "damping_ratio"]
    assert module is bearstudy.modes and len(table) == len(module.modes())
    with pytest.raises(ParameterError, match=r"params = \{'speed': 1\} is invalid"):
        bearstudy.modes(params={"speed": 1})
    with pytest.raises(ParameterError, match="t = '0' is invalid"):
        bearstudy.modes(t="0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isfinite(bearstudy.modes(t=0.0)["frequency"]).all()
