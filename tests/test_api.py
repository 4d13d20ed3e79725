"""The runner's dataset, zarr round trip, parameter validation, metrics and the CLI."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from bearstudy import ParameterError, Params, ResultError, SolverSettings, open_result, simulate, write_result
from bearstudy import metrics as M
from bearstudy.cli import main

SHORT = dict(duration=0.012, settle=0.002)


@pytest.fixture(scope="module")
def ds():
    return simulate(**SHORT)


def test_dataset_layout_units_and_attrs(ds):
    assert ds.sizes["time"] == 200 and ds.sizes["roller"] == 13
    np.testing.assert_allclose(np.diff(ds.time.values), 1 / 20000)
    assert ds.time.values[0] == pytest.approx(0.002)
    for name in ["x_o", "y_o", "ax_o", "ay_o", "x_i", "y_i", "ax_i", "ay_i", "cage_speed",
                 "spin_speed", "orbit_speed", "displacement", "P_i", "P_o", "ptp", "rms", "rm",
                 "kurtosis", "roller_slip_rate", "cage_slip_rate", "roller_displacement"]:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
        assert np.all(np.isfinite(ds[name].values)), name
    for key in ("param_speed", "param_k_i", "param_friction_sign", "solver_method", "solver_rtol",
                "n_accepted", "n_rejected", "n_rhs", "wall_time", "bearstudy_version", "variant"):
        assert key in ds.attrs, key
    assert ds.attrs["variant"] == "consistent"


def test_accelerations_come_from_the_equations_of_motion(ds):
    """a = dv/dt: the sampled acceleration matches the derivative of the sampled velocity."""
    dt = 1 / 20000
    for ax in ("ax_o", "ay_i"):
        v = ds["v" + ax[1:]].values
        central = (v[2:] - v[:-2]) / (2 * dt)
        a = ds[ax].values[1:-1]
        # the 100 kHz content aliases in a difference at 20 kHz: compare the smooth part
        assert np.corrcoef(central, a)[0, 1] > 0.9


def test_metrics_are_those_of_the_signals(ds):
    a = ds.ax_o.values
    assert float(ds.ptp.sel(signal="ax_o")) == pytest.approx(a.max() - a.min())
    assert float(ds.rms.sel(signal="ax_o")) == pytest.approx(np.sqrt(np.mean(a**2)))
    assert float(ds.rm.sel(signal="ax_o")) == pytest.approx(np.mean(np.abs(a)))


def test_zarr_round_trip_is_identical(ds, tmp_path):
    path = write_result(ds, tmp_path / "run.zarr")
    back = open_result(path)
    xr.testing.assert_identical(ds, back)
    assert not list(tmp_path.glob(".run.zarr.tmp-*"))


def test_same_input_gives_same_bytes(ds):
    again = simulate(**SHORT)
    for name in ds.data_vars:
        np.testing.assert_array_equal(ds[name].values, again[name].values)


def test_broken_and_foreign_stores_give_clear_errors(tmp_path):
    with pytest.raises(ResultError, match="no such result store"):
        open_result(tmp_path / "missing.zarr")
    (tmp_path / "junk.zarr").mkdir()
    (tmp_path / "junk.zarr" / "zarr.json").write_text("{not json")
    with pytest.raises(ResultError, match="not a readable zarr store"):
        open_result(tmp_path / "junk.zarr")
    xr.Dataset({"a": ("x", np.arange(3))}).to_zarr(tmp_path / "foreign.zarr")
    with pytest.raises(ResultError, match="not a bearstudy result"):
        open_result(tmp_path / "foreign.zarr")


@pytest.mark.parametrize("kwargs, match", [
    ({"speed": -1}, r"speed = -1 is invalid: allowed is a finite number >= 0"),
    ({"m_in": 0.0}, r"m_in = 0.0 is invalid: allowed is a finite number > 0"),
    ({"load": float("nan")}, r"load = nan is invalid"),
    ({"gravity": -0.5}, r"gravity = -0.5 is invalid"),
    ({"Z": 30}, r"Z = 30 is invalid: 30 rollers .* do not fit"),
    ({"r_r": 3.0e-3}, r"no radial clearance"),
    ({"friction_sign": "backwards"}, r"friction_sign = 'backwards' is invalid: allowed is one of"),
])
def test_parameter_errors_name_field_value_and_range(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Params(**kwargs)


def test_unknown_key_gets_did_you_mean():
    with pytest.raises(ParameterError, match="unknown parameter 'sped'; did you mean 'speed'"):
        Params.from_dict({"sped": 3000})
    with pytest.raises(ParameterError, match="did you mean 'duration'"):
        simulate(duraton=0.1)


@pytest.mark.parametrize("kwargs, match", [
    ({"settle": 1.0, "duration": 0.5}, r"settle = 1 s is invalid: allowed is 0 <= settle < duration"),
    ({"sample_rate": 1.0, "duration": 0.5, "settle": 0.1}, r"at least 2 samples"),
    ({"method": "euler"}, r"method = 'euler' is invalid: allowed is one of 'rk4', 'dp54', 'dop853'"),
    ({"rtol": 0.0}, r"rtol = 0.0 is invalid"),
])
def test_solver_setting_errors(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        SolverSettings(**kwargs)


def test_paper_variant_switches_every_item():
    p = Params.from_dict({}, variant="paper")
    assert (p.beta, p.friction_sign, p.outer_contact, p.roller_inertia, p.slip_speed) == (
        "paper", "paper", "paper", "paper", "cage")
    assert p.variant == "paper" and Params().variant == "consistent"
    assert Params(beta="paper").variant == "custom"


@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=200))
@settings(max_examples=200, deadline=None)
def test_metric_properties(values):
    x = np.array(values)
    assert M.ptp(x) >= 0
    assert M.rms(x) >= M.rectified_mean(x) * (1 - 1e-12)


def test_kurtosis_of_sine_and_noise():
    t = np.arange(100000) / 100000
    assert M.kurtosis(np.sin(2 * np.pi * 50 * t)) == pytest.approx(1.5, abs=1e-3)
    noise = np.random.default_rng(0).normal(size=200000)
    assert M.kurtosis(noise) == pytest.approx(3.0, abs=0.05)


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


def test_cli_bad_input_exits_2_with_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "bearstudy.cli", "simulate", "--speed", "-5",
                           "--out", str(tmp_path / "x.zarr")], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "speed = -5.0 is invalid" in lines[0] and ">= 0" in lines[0]
    assert not (tmp_path / "x.zarr").exists()


def test_cli_help():
    for args in (["--help"], ["simulate", "--help"], ["show", "--help"]):
        proc = subprocess.run([sys.executable, "-m", "bearstudy.cli", *args], capture_output=True,
                              text=True)
        assert proc.returncode == 0 and "usage:" in proc.stdout
