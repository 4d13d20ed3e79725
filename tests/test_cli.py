"""The command line: simulate, show, help, and the exit codes."""

import subprocess
import sys

from bearstudy.cli import main


def test_cli_simulate_and_show(tmp_path, capsys):
    out = tmp_path / "run.zarr"
    rc = main(["simulate", "--duration", "0.006", "--settle", "0.001", "--no-progress",
               "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and out.exists()
    assert "ax_o" in text and "roller slip rate" in text
    assert main(["show", str(out)]) == 0
    shown = capsys.readouterr().out
    assert "param_speed" in shown and "solver_method" in shown


def test_cli_help():
    for args in (["--help"], ["simulate", "--help"], ["show", "--help"]):
        proc = subprocess.run([sys.executable, "-m", "bearstudy.cli", *args], capture_output=True,
                              text=True)
        assert proc.returncode == 0 and "usage:" in proc.stdout


def test_cli_solver_fault_exits_1_and_writes_nothing(tmp_path):
    out = tmp_path / "x.zarr"
    proc = subprocess.run([sys.executable, "-m", "bearstudy.cli", "simulate", "--duration", "0.01",
                           "--settle", "0", "--max-steps", "50", "--no-progress", "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "step budget" in lines[0] and "t = " in lines[0] and "h = " in lines[0]
    assert not out.exists() and not list(tmp_path.iterdir())


def test_cli_version_and_python_m(capsys):
    from importlib.metadata import version

    proc = subprocess.run([sys.executable, "-m", "bearstudy", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"bearstudy {version('bearstudy')}"
    proc = subprocess.run([sys.executable, "-m", "bearstudy", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "simulate" in proc.stdout and "`" not in proc.stdout


def test_simulate_options_come_from_the_field_tables(capsys):
    from bearstudy import FIELDS
    from bearstudy.cli import build_parser
    from bearstudy.settings import SOLVER_FIELDS

    sim = build_parser()._subparsers._group_actions[0].choices["simulate"]
    options = {a.dest: a for a in sim._actions}
    for name, spec in {**FIELDS, **SOLVER_FIELDS}.items():
        action = options[name]
        assert action.option_strings == [f"--{name.replace('_', '-')}"]
        assert spec.long_name.replace("%", "%%") in action.help and "(default " in action.help
        if spec.unit not in ("", "1"):
            assert f"[{spec.unit}]" in action.help
        if spec.choices is not None and set(spec.choices) != {False, True}:
            assert all(str(c) in action.metavar for c in spec.choices)
    assert "(default dop853)" in options["method"].help


def _diverged_store(tmp_path):
    from bearstudy import write_result
    from bearstudy.plans import Case
    from bearstudy.runner import run_case

    solver = {"duration": 0.012, "settle": 0.002, "max_steps": 30}
    case = Case("causes", "budget", {"cause": "budget"}, {"variant": "consistent"}, solver, True)
    return write_result(run_case(case), tmp_path / "budget.zarr")


def test_show_a_diverged_run_says_so(tmp_path, capsys):
    store = _diverged_store(tmp_path)
    assert main(["show", str(store)]) == 0
    text = capsys.readouterr().out
    status = [line for line in text.splitlines() if line.startswith("status:")]
    assert len(status) == 1 and "diverged at t = " in status[0] and "step budget" in status[0]
    assert "nan" not in text.lower() and "n_accepted" not in text
    assert not [line for line in text.splitlines() if line.split()[-1:] == ["-1"]]
    assert "PTP" not in text


def test_show_a_study_store_prints_its_grid_and_metrics(tmp_path, capsys):
    from bearstudy import write_result
    from bearstudy.aggregate import aggregate
    from bearstudy.plans import Case, Study
    from bearstudy.runner import run_case

    solver = {"duration": 0.012, "settle": 0.002, "max_steps": 100000}
    cases = {f"consistent_gravity{g}": Case("gravity", f"consistent_gravity{g}",
                                            {"variant": "consistent", "gravity": g},
                                            {"variant": "consistent", "gravity": g}, solver, False)
             for g in (0.5, 2.0)}
    study = Study("gravity", ("variant", "gravity"), cases)
    paths = {n: str(write_result(run_case(c), tmp_path / f"{n}.zarr")) for n, c in cases.items()}
    store = write_result(aggregate(study, paths), tmp_path / "gravity.zarr")
    assert main(["show", str(store)]) == 0
    text = capsys.readouterr().out
    assert "study: gravity (Sect 4.1, Fig 6: grid over gravity), 2 cases" in text
    assert "gravity [g0]: 0.5, 2" in text
    assert "variant (1), gravity (2)" in text
    rows = [line for line in text.splitlines() if line.rstrip().endswith(" ok")]
    assert len(rows) == 2 and "nan" not in text.lower()
    # the causes: one failed run among finished ones
    causes = Study("causes", ("cause",), {"budget": Case("causes", "budget", {"cause": "budget"},
                                                         {"variant": "consistent"},
                                                         {**solver, "max_steps": 30}, True)})
    agg = aggregate(causes, {"budget": str(_diverged_store(tmp_path))})
    store = write_result(agg, tmp_path / "causes.zarr")
    assert main(["show", str(store)]) == 0
    text = capsys.readouterr().out
    assert "cause: budget" in text and text.count("failed") >= 2 and "nan" not in text.lower()


def test_no_equilibrium_start_exits_1_with_one_line(tmp_path, monkeypatch, capsys):
    from bearstudy import equilibrium

    def no_start(params):
        raise equilibrium.EquilibriumError("equilibrium solve did not converge: largest force\nresidual 3 N")

    monkeypatch.setattr(equilibrium, "equilibrium_state", no_start)
    out = tmp_path / "x.zarr"
    assert main(["simulate", "--duration", "0.01", "--settle", "0", "--no-progress", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no equilibrium start" in err[0] and "residual 3 N" in err[0]
    assert not out.exists()
