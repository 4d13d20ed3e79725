"""Ensembles (issue 23): members bitwise the same whatever the threads, the member dimension and
the bands over members with units, the perturbation reproducible and bounded, every bad value a
named one-line error with nothing written, the memory guard counting every member, and the
workflow's ensemble rule end to end on the tiny config."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import ROOT

from bearstudy import ParameterError, Params, SimulationError, open_result, simulate, simulate_ensemble
from bearstudy.ensemble import (
    BAND,
    BAND_METRICS,
    check_ensemble_memory,
    member_factors,
    perturb_limit,
    plan_ensemble,
    plan_ensemble_under,
)
from bearstudy.plans import ConfigError
from bearstudy.settings import SolverSettings

SHORT = dict(duration=0.012, settle=0.002)


def same_data(a, b) -> None:
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name


@pytest.fixture(scope="module")
def three():
    """Three members, perturbed visibly (1e-4), on one and on two threads."""
    one = simulate_ensemble(members=3, perturb=1e-4, seed=7, threads=1, **SHORT)
    two = simulate_ensemble(members=3, perturb=1e-4, seed=7, threads=2, **SHORT)
    return one, two


def test_members_are_the_same_bits_with_one_and_two_threads(three):
    one, two = three
    assert one.attrs["ensemble_threads"] == 1 and two.attrs["ensemble_threads"] == 2
    same_data(one, two)
    # member 0 is the unperturbed run: the bits of simulate
    run = simulate(**SHORT)
    for name in run.data_vars:
        assert run[name].values.tobytes() == one[name].isel(member=0).values.tobytes(), name
    # and the perturbation did something: the members differ
    assert not np.array_equal(one.ax_o.isel(member=1).values, one.ax_o.isel(member=2).values)


def test_member_dimension_bands_and_units(three):
    ds = three[0]
    assert ds.sizes["member"] == 3 and ds.ax_o.dims == ("member", "time")
    assert ds.ptp.dims == ("member", "signal") and ds.spin_speed.dims == ("member", "time", "roller")
    np.testing.assert_array_equal(ds.member.values, [0, 1, 2])
    for name in BAND_METRICS:
        for suffix, (q, _) in BAND.items():
            band = ds[f"{name}_{suffix}"]
            assert "member" not in band.dims
            np.testing.assert_array_equal(band.values, np.percentile(ds[name].values, q, axis=0))
            assert band.attrs["units"] == ds[name].attrs["units"] and band.attrs["long_name"]
    assert np.all(ds.ptp_p10.values <= ds.ptp_median.values)
    assert np.all(ds.ptp_median.values <= ds.ptp_p90.values)
    for name, var in ds.variables.items():
        assert "long_name" in var.attrs, name
        if var.dtype.kind == "f":
            assert "units" in var.attrs, name
    a = ds.attrs
    assert (a["ensemble_members"], a["ensemble_perturb"], a["ensemble_seed"]) == (3, 1e-4, 7)
    assert "orbit_speed" in a["ensemble_perturbed_state"]
    assert "member 0 unperturbed" in a["ensemble_perturbation"]
    # the start: member k's revolution speeds are the cage speed x its factors
    assert np.all(ds.perturbation.isel(member=0).values == 0.0)
    assert np.all(np.abs(ds.perturbation.values) <= 1e-4) and np.any(ds.perturbation.values != 0.0)
    assert list(ds.n_accepted.dims) == ["member"] and np.all(ds.n_accepted.values > 0)


def test_perturbation_is_reproducible_and_independent_of_the_member_count():
    a = member_factors(5, 1e-3, 11, 13)
    np.testing.assert_array_equal(a[:3], member_factors(3, 1e-3, 11, 13))
    np.testing.assert_array_equal(a, member_factors(5, 1e-3, 11, 13))
    assert not np.array_equal(a[1:], member_factors(5, 1e-3, 12, 13)[1:])
    assert np.all(a[0] == 1.0) and np.all(np.abs(a - 1.0) <= 1e-3)
    # the draws fill [-1, 1] (uniform), not a narrower law
    xi = (member_factors(400, 1.0 - 1e-12, 0, 13)[1:] - 1.0).ravel()
    assert xi.min() < -0.95 and xi.max() > 0.95 and abs(xi.mean()) < 0.05


def test_basin_bound_from_the_traction_law():
    p = Params(speed=3000)
    # perturb x cage speed x r_o = v_sat at the bound (Eqs 15, 20, 21, 33)
    assert perturb_limit(p) * p.cage_pure * p.r_o == pytest.approx(p.v_sat, rel=1e-12)
    assert perturb_limit(Params(speed=6000)) == pytest.approx(perturb_limit(p) / 2, rel=1e-12)
    with pytest.raises(ParameterError, match=r"perturb = 0.02 is invalid: the start would leave"):
        simulate_ensemble(members=2, perturb=0.02, **SHORT)


@pytest.mark.parametrize("kwargs, match", [
    (dict(members=0, perturb=1e-6), r"members = 0 is invalid: allowed is an integer >= 1"),
    (dict(members=2.5, perturb=1e-6), r"members = 2.5 is invalid"),
    (dict(members=2, perturb=-1e-6), r"perturb = -1e-06 is invalid: allowed is a finite number >= 0"),
    (dict(members=2, perturb=float("nan")), r"perturb = nan is invalid"),
    (dict(members=2, perturb=1e-6, seed=1.5), r"seed = 1.5 is invalid: allowed is an integer >= 0"),
    (dict(members=2, perturb=1e-6, seed="1"), r"seed = '1' is invalid"),
    (dict(members=2, perturb=1e-6, seed=-1), r"seed = -1 is invalid"),
    (dict(members=2, perturb=1e-6, threads=0), r"threads = 0 is invalid"),
    (dict(members=2, perturb=1e-6, speed=0.0), r"perturb = 1e-06 is invalid at speed = 0"),
])
def test_bad_values_are_named_errors(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        simulate_ensemble(**kwargs, **SHORT)


def test_threads_from_the_option_the_environment_or_the_cores(monkeypatch):
    from bearstudy.ensemble import resolve_threads

    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    assert resolve_threads(None, 64) == min(64, len(os.sched_getaffinity(0)))
    assert resolve_threads(None, 1) == 1  # never more than the members
    monkeypatch.setenv("NUMBA_NUM_THREADS", "3")
    assert resolve_threads(None, 8) == 3 and resolve_threads(2, 8) == 2  # the option wins
    monkeypatch.setenv("NUMBA_NUM_THREADS", "x")
    with pytest.raises(ParameterError, match="NUMBA_NUM_THREADS = 'x' is invalid"):
        resolve_threads(None, 8)


def cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "bearstudy.cli", "simulate", *args], capture_output=True,
                          text=True, env=env)


@pytest.mark.parametrize("args, match", [
    (["--ensemble", "0", "--perturb", "1e-6"], "ensemble = 0 is invalid"),
    (["--ensemble", "2", "--perturb", "-1"], "perturb = -1.0 is invalid"),
    (["--ensemble", "2", "--perturb", "0.5"], "leave the rolling equilibrium's basin"),
    (["--ensemble", "2", "--perturb", "1e-6", "--seed", "1.5"], "seed = 1.5 is invalid"),
    (["--ensemble", "2", "--perturb", "1e-6", "--seed", "x"], "seed = 'x' is invalid"),
    (["--ensemble", "2"], "--perturb is missing"),
    (["--perturb", "1e-6"], "--perturb 1e-6 is invalid without --ensemble"),
])
def test_cli_bad_values_exit_2_with_one_line_and_nothing_written(tmp_path, args, match):
    out = tmp_path / "e.zarr"
    proc = cli("--out", str(out), "--duration", "0.01", "--settle", "0.002", *args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], proc.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_memory_guard_counts_every_member(tmp_path, monkeypatch):
    settings = SolverSettings(duration=0.1, settle=0.0)  # 2000 samples
    one = settings.memory_bytes(13)
    monkeypatch.setenv("BEARSTUDY_MAX_MEMORY", str(int(2.5 * one)))
    check_ensemble_memory(settings, 13, 2)  # two fit
    with pytest.raises(ParameterError, match=r"members = 3 is invalid .* allowed is members <= 2"):
        check_ensemble_memory(settings, 13, 3)
    with pytest.raises(ParameterError, match=r"members = 3 is invalid"):
        simulate_ensemble(members=3, perturb=1e-6, settings=settings)
    out = tmp_path / "e.zarr"
    proc = cli("--out", str(out), "--duration", "0.1", "--settle", "0", "--ensemble", "3",
               "--perturb", "1e-6", env={**os.environ, "BEARSTUDY_MAX_MEMORY": str(int(2.5 * one))})
    assert proc.returncode == 2 and "members = 3 is invalid" in proc.stderr and not out.exists()


def test_a_member_fault_raises_unless_tolerated():
    with pytest.raises(SimulationError, match="step budget"):
        simulate_ensemble(members=2, perturb=1e-6, max_steps=100, threads=2, **SHORT)
    ds = simulate_ensemble(members=2, perturb=1e-6, max_steps=100, threads=2, tolerate_divergence=True,
                           **SHORT)
    assert list(ds.diverged.values) == [1, 1] and ds.attrs["status"] == "diverged"
    assert np.all(np.isnan(ds.ptp_median.values))


def test_cli_writes_one_store_that_show_reads(tmp_path):
    out = tmp_path / "e.zarr"
    proc = cli("--out", str(out), "--duration", "0.01", "--settle", "0.002", "--ensemble", "2",
               "--perturb", "1e-5", "--seed", "3", "--threads", "2", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert "PTP median" in proc.stdout and "2 members on 2 threads" in proc.stdout
    ds = open_result(out)
    assert ds.sizes["member"] == 2 and ds.attrs["ensemble_seed"] == 3
    api = simulate_ensemble(members=2, perturb=1e-5, seed=3, duration=0.01, settle=0.002)
    np.testing.assert_array_equal(ds.ax_o.values, api.ax_o.values)
    show = subprocess.run([sys.executable, "-m", "bearstudy.cli", "show", str(out)], capture_output=True,
                          text=True)
    assert show.returncode == 0 and "ensemble of 2" in show.stdout and "PTP median" in show.stdout


def base_config(**ensemble):
    cfg = yaml.safe_load((ROOT / ".test" / "config.yaml").read_text())
    cfg["ensemble"] = {**cfg["ensemble"], **ensemble}
    return cfg


def test_plan_expresses_the_eq5_readings_at_two_settings():
    cfg = base_config(settings={"rk4": {"method": "rk4", "h": 2e-7}, "dop853": {"max_step": 1.25e-6}},
                      cases=[{"name": n, "ablation": n} for n in ("only_beta", "pair_beta_inertia",
                                                                  "pair_beta_outer")])
    plan = plan_ensemble(cfg)
    assert list(plan.cases) == [f"{c}__{s}" for c in ("only_beta", "pair_beta_inertia", "pair_beta_outer")
                                for s in ("rk4", "dop853")]
    case = plan.cases["pair_beta_inertia__rk4"]
    assert case.params["beta"] == "paper" and case.params["roller_inertia"] == "paper"
    assert case.params["outer_contact"] == "relative" and case.solver["method"] == "rk4"
    assert case.coords["readings"] == "beta+roller_inertia" and case.tolerate_divergence
    assert plan.spec("only_beta__dop853")["members"] == 2
    assert plan_ensemble({**cfg, "ensemble": None}) is None


@pytest.mark.parametrize("change, match", [
    (dict(members=0), r"ensemble\.members = 0 is invalid"),
    (dict(perturb=0.5), r"ensemble \(consistent\): perturb = 0.5 is invalid"),
    (dict(seed=1.5), r"ensemble\.seed = 1.5 is invalid"),
    (dict(cases=[{"name": "x", "ablation": "only_betta"}]), r"did you mean 'only_beta'"),
    (dict(cases=[{"name": "a b"}]), r"ensemble\.cases\[0\]\.name = 'a b' is invalid"),
    (dict(cases=[]), r"ensemble\.cases = \[\] is invalid"),
    (dict(window=0.01234), r"ensemble\.window = 0.01234 s is invalid"),
    (dict(members=10**5, solver={"duration": 1.0, "settle": 0.0}), r"members = 100000 is invalid"),
    (dict(extra=1), r"ensemble\.extra is unknown"),
])
def test_plan_refuses_bad_values_with_their_key(change, match):
    with pytest.raises(ConfigError, match=match):
        plan_ensemble(base_config(**change))


def test_workflow_ensembles_end_to_end(tiny_run):
    cfg = yaml.safe_load((ROOT / ".test" / "config.yaml").read_text())["ensemble"]
    names = [c["name"] for c in cfg["cases"]]
    for name in names:
        run = open_result(tiny_run / "results" / "runs" / "ensemble" / f"{name}.zarr")
        assert run.sizes["member"] == cfg["members"] and run.attrs["ensemble_seed"] == cfg["seed"]
        assert run.attrs["case"] == name
    agg = open_result(tiny_run / "results" / "ensemble.zarr")
    assert list(agg.case.values) == names and agg.ptp.dims == ("case", "member", "signal", "window")
    assert agg.sizes["window"] == round(cfg["solver"]["duration"] / cfg["window"])
    for m in ("ptp", "rms"):
        for q in BAND:
            band = agg[f"{m}_{q}"]
            assert band.dims == ("case", "signal", "window") and band.attrs["units"] == "m s-2"
            assert np.all(np.isfinite(band.values))
    np.testing.assert_array_equal(agg.ptp_median.values, np.median(agg.ptp.values, axis=1))
    assert str(agg.readings.sel(case="only_beta").values) == "beta"
    log = (tiny_run / "results" / "logs" / "simulate" / "ensemble" / f"{names[0]}.log").read_text()
    assert "written results/runs/ensemble" in log and "integration" in log
    show = subprocess.run([sys.executable, "-m", "bearstudy.cli", "show", str(tiny_run / "results" /
                                                                              "ensemble.zarr")],
                          capture_output=True, text=True)
    assert show.returncode == 0 and all(name in show.stdout for name in names), show.stderr
    # issue 20: Table 2's point under the one case of ensemble.under, with the inner ring's signals,
    # and report section 6.0 from both stores, Fig 4 with the ensembles' bars
    under = open_result(tiny_run / "results" / "ensemble_under.zarr")
    assert list(under.case.values) == ["only_beta__m_out5"] and under.attrs["study"] == "ensemble_under"
    assert list(under.signal.values) == ["ax_o", "ay_o", "ax_i", "ay_i"]
    assert under.sizes["member"] == cfg["under"]["members"] and under.value.values.tolist() == [5.0]
    assert str(under.base.values[0]) == "only_beta" and str(under.field.values[0]) == "m_out"
    assert json.loads(agg.attrs["claim_span"]) == cfg["claim"]
    report = (tiny_run / "results" / "report.md").read_text()
    section = report.split("### 6.0")[1].split("### 6.1")[0]
    assert "The reading chosen by fit: `" in section and "| Table 2: PTP ax_o at m_out = 5 kg" in section
    assert "Closing note" in section


def test_the_solver_releases_the_gil_and_still_caches():
    from numba.core.caching import NullCache

    from bearstudy import integrators as I

    for f in (I.solve, I.first_step):  # the members' threads run in parallel only without the GIL
        assert f.targetoptions.get("nogil") is True, f
        assert not isinstance(f._cache, NullCache), f  # cache=True: the on-disk cache still serves it
        assert f.signatures  # compiled from its explicit signature, as before


def test_plan_under_runs_the_mass_and_gravity_grids_under_every_case():
    cfg = base_config(settings={"rk4": {"method": "rk4", "h": 2e-7}, "dop853": {"max_step": 1.25e-6}},
                      cases=[{"name": n, "ablation": n} for n in ("only_beta", "pair_beta_inertia")],
                      under={"members": 3, "setting": "dop853", "grids": {"m_in": [5, 15], "m_out": [10]}})
    plan = plan_ensemble_under(cfg)
    # a fixed order (m_out, m_in, gravity) whatever the config's key order; every case
    assert list(plan.cases) == [f"{c}__{p}" for c in ("only_beta", "pair_beta_inertia")
                                for p in ("m_out10", "m_in5", "m_in15")]
    case = plan.cases["pair_beta_inertia__m_in15"]
    assert case.params["m_in"] == 15 and case.params["beta"] == case.params["roller_inertia"] == "paper"
    assert case.solver["max_step"] == 1.25e-6 and "h" not in case.solver
    assert case.coords == {"case": "pair_beta_inertia__m_in15", "base": "pair_beta_inertia",
                           "readings": "beta+roller_inertia", "setting_name": "dop853", "field": "m_in",
                           "value": 15.0}
    assert plan.spec("only_beta__m_out10")["members"] == 3
    only = plan_ensemble_under({**cfg, "ensemble": {**cfg["ensemble"], "under": {
        "grids": {"gravity": [1]}, "cases": ["only_beta"]}}})
    assert list(only.cases) == ["only_beta__gravity1"] and only.members == 4  # the default
    assert plan_ensemble_under(base_config(under=None)) is None


@pytest.mark.parametrize("under, match", [
    ({"grids": {"m_out": [5]}, "members": 0}, r"ensemble\.under\.members = 0 is invalid"),
    ({"grids": {"speed": [5]}}, r"ensemble\.under\.grids\.speed is invalid"),
    ({"grids": {}}, r"ensemble\.under\.grids is missing"),
    ({"grids": {"m_out": [5]}, "setting": "rk5"}, r"ensemble\.under\.setting = 'rk5' is invalid"),
    ({"grids": {"m_out": [5]}, "cases": ["nope"]}, r"ensemble\.under\.cases = \['nope'\] is invalid"),
    ({"grids": {"m_out": [-5]}}, r"m_out = -5 is invalid"),
    ({"grids": {"m_out": [5]}, "extra": 1}, r"ensemble\.under\.extra is unknown"),
])
def test_plan_under_refuses_bad_values_with_their_key(under, match):
    with pytest.raises(ConfigError, match=match):
        plan_ensemble_under(base_config(under=under))


@pytest.mark.parametrize("claim", [[1.0], [2.0, 1.0], ["a", 1], 5])
def test_plan_refuses_a_bad_claim_span(claim):
    with pytest.raises(ConfigError, match=r"ensemble\.claim = .* is invalid"):
        plan_ensemble(base_config(claim=claim))


def test_the_production_ensembles_run_at_two_settings_that_resolve_the_growing_pocket_mode():
    """config.yaml's ensemble settings pass docs/reproduction.md's test for a case that runs away
    (numerical rate error at most 0.02 s-1, 5 % of amplitude over 2.5 s) at the growing 37.2 kHz
    single-roller pocket mode (frozen-time growth +67 to +491 s-1, docs/model.md (a)), at the step
    each takes at most, over the whole 2.5 s; the two settings differ (truncation errors 16x apart);
    and neither turns the decaying 124.6 kHz collective mode (-3 s-1) into a growing one."""
    from bearstudy.ablation import numerical_damping

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    plan = plan_ensemble(cfg)
    under = plan_ensemble_under(cfg)
    assert plan.members >= 8 and under.members >= 4 and plan.claim == (1.2, 2.5)
    steps = set()
    growing = np.array([491 + 2j * np.pi * 37.2e3, 67 + 2j * np.pi * 37.2e3])
    collective = np.array([-3 + 2j * np.pi * 124.6e3])
    for case in [*plan.cases.values(), *under.cases.values()]:
        s = SolverSettings(**case.solver)
        assert s.duration == 2.5 and s.settle == 0.0
        step = s.h if s.method == "rk4" else s.max_step
        assert np.all(np.abs(numerical_damping(s.method, step, growing)) <= 0.02), (case.name, s.method, step)
        # the numerical rate of the collective mode, ln|R(h lambda)| / h = Re(lambda) - damping, stays < 0
        assert np.all(-3 - numerical_damping(s.method, step, collective) < 0.0), (case.name, s.method, step)
        steps.add((s.method, step))
    assert len({(c.solver["method"], c.solver.get("h")) for c in plan.cases.values()}) == 2
    assert len(steps) == 2
    assert {c.coords["base"] for c in under.cases.values()} == {c.coords["base"] for c in plan.cases.values()}
