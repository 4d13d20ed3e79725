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
