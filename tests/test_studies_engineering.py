"""The studies beyond the paper (issues 9 and 10): their plans, their aggregates (dims, units,
the load zone, the envelope results), the report's rules on synthetic data, Harris' load zone as
bearstudy.theory solves it, and the README's one line that loads the defects data set."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from bearstudy import engineering as E
from bearstudy import theory
from bearstudy.params import CLEARANCE_GROUPS, Params
from bearstudy.plans import ConfigError, plan
from bearstudy.report_engineering import sections

ROOT = Path(__file__).resolve().parents[1]
PAPER = {"validation": {"base": {"speed": 3000, "load": 20, "gravity": 1}},
         "gravity": {"grid": {"gravity": [1.0]}}, "load_speed": {"grid": {"load": [20], "speed": [3000]}},
         "mass_out": {"grid": {"m_out": [5]}}, "mass_in": {"grid": {"m_in": [5]}}}
TINY = {"duration": 0.03, "settle": 0.01, "sample_rate": 50000}


def config(**studies):
    return {"variants": ["consistent", "paper"], "solver": {"duration": 0.012, "settle": 0.002},
            "studies": {**PAPER, **studies}}


CLEARANCE_CFG = {"grid": {"clearance": ["C2", "CN", "C3", "C4"], "load": [10, 30, 100, 300, 1000],
                          "speed": [1000, 3000, 6000]}}
DEFECTS_CFG = {"base": {"speed": 3000, "load": 200, "defect_depth": 2e-4},
               "grid": {"defect": ["none", "outer", "inner", "roller"], "defect_width": [5e-4, 1e-3, 2e-3]}}


# ----------------------------------------------------------------------------------- plans
def test_plans_name_every_case_by_group_and_run_the_engineering_bearing():
    p = plan(config(clearance=CLEARANCE_CFG, defects=DEFECTS_CFG))
    cl, de = p["clearance"], p["defects"]
    assert cl.dims == ("variant", "clearance", "load", "speed")
    assert de.dims == ("variant", "defect", "defect_width")
    assert len(cl.cases) == 4 * 5 * 3 and len(de.cases) == 4 * 3
    case = cl.cases["engineering_clearanceCN_load100_speed3000"]
    assert case.coords == {"variant": "engineering", "clearance": CLEARANCE_GROUPS["CN"], "load": 100,
                           "speed": 3000}
    assert case.params["variant"] == "engineering" and not case.tolerate_divergence
    assert Params.from_dict(case.params).clearance == CLEARANCE_GROUPS["CN"]
    kinds = ("none", "outer", "inner", "roller")
    assert set(de.cases) == {f"engineering_defect{k}_defect_width{w}" for k in kinds
                             for w in ("0.0005", "0.001", "0.002")}
    run = Params.from_dict(de.cases["engineering_defectroller_defect_width0.002"].params)
    assert (run.defect, run.defect_width, run.defect_depth) == ("roller", 2e-3, 2e-4)
    assert run.load_mode == "constant" and run.ring_gravity
    # the paper's studies keep the config's variants
    assert {c.coords["variant"] for c in p["gravity"].cases.values()} == {"consistent", "paper"}


def test_studies_beyond_the_paper_are_optional_and_checked_by_key():
    assert "clearance" not in plan(config()) and "defects" not in plan(config())
    with pytest.raises(ConfigError, match=r"studies\.clearance\.grid\.clearance\[1\]: clearance = 'CX'"):
        plan(config(clearance={"grid": {"clearance": ["CN", "CX"], "load": [10], "speed": [3000]}}))
    with pytest.raises(ConfigError, match=r"studies\.defects\.grid\.defect\[0\]: defect = 'crack'"):
        plan(config(defects={"grid": {"defect": ["crack"], "defect_width": [1e-3]}}))
    with pytest.raises(ConfigError, match=r"studies\.clearance\.grid\.speed is missing"):
        plan(config(clearance={"grid": {"clearance": ["CN"], "load": [10]}}))
    with pytest.raises(ConfigError, match=r"studies\.defects\.variants\[0\] = 'exact' is invalid"):
        plan(config(defects={**DEFECTS_CFG, "variants": ["exact"]}))
    both = plan(config(defects={**DEFECTS_CFG, "variants": ["engineering", "consistent"]}))["defects"]
    assert {c.coords["variant"] for c in both.cases.values()} == {"engineering", "consistent"}


def test_shipped_configs_plan_both_studies():
    import yaml

    for path in ("config.yaml", ".test/config.yaml"):
        cfg = yaml.safe_load((ROOT / path).read_text())
        if path != "config.yaml":  # snakemake lays the tiny config over config.yaml
            base = yaml.safe_load((ROOT / "config.yaml").read_text())
            cfg = {**base, **cfg, "studies": {**base["studies"], **cfg["studies"]}}
        p = plan(cfg)
        assert p["clearance"].cases and p["defects"].cases, path
        variants = {c.coords["variant"] for s in ("clearance", "defects") for c in p[s].cases.values()}
        assert variants == {"engineering"}


def test_every_figure_of_plots_studies_is_registered_for_its_study():
    import inspect

    from bearstudy import plots_studies, registry

    drawn = {name for name, f in inspect.getmembers(plots_studies, inspect.isfunction)
             if f.__module__ == plots_studies.__name__ and not name.startswith("_")}
    entries = {k: v for k, v in registry.FIGURES.items() if v.function.startswith("plots_studies:")}
    assert {v.function.split(":")[1] for v in entries.values()} == drawn
    for name, spec in entries.items():
        assert spec.studies == (name.split("_")[0],) and spec.section.startswith("Beyond the paper")


# ----------------------------------------------------------------------------------- theory
def test_harris_load_integral_and_zone():
    """Harris & Kotzalas Table 7.1: J_r(0.5) = 0.2453 for n = 1.1; a zone's own statics."""
    assert theory.load_integral(0.5, 1.1) == pytest.approx(0.2453, abs=1e-4)
    assert theory.load_zone_angle(0.5) == pytest.approx(math.pi / 2)
    K_n = theory.contact_constant(6.02e9, 6.02e9)
    assert K_n == pytest.approx(6.02e9 * 2 ** (-10 / 9))
    psi = 2 * np.pi * np.arange(13) / 13 + 0.1
    zone = theory.harris_load_zone(500.0, 3.25e-5, 13, K_n, psi=psi)
    assert np.sum(zone.load(psi) * np.cos(psi)) == pytest.approx(500.0, rel=1e-9)  # statics
    assert math.cos(zone.psi_l) == pytest.approx(3.25e-5 / (2 * zone.delta_r))
    # no clearance, a large Z: half the rollers loaded (eps = 0.5), the continuous J_r
    cont = theory.harris_load_zone(500.0, 0.0, 13, K_n)
    assert cont.eps == pytest.approx(0.5) and cont.psi_l == pytest.approx(math.pi / 2)
    with pytest.raises(Exception, match="F_r = -1"):
        theory.harris_load_zone(-1.0, 0.0, 13, K_n)


def test_binned_load_zone_carries_the_load():
    """Phase-averaged on bins, Harris' discrete zone still carries F_r: the mean load density
    Z/(2 pi) x mean load, its vertical component integrated over the angle, is F_r."""
    K_n = theory.contact_constant(6.02e9, 6.02e9)
    edges = np.deg2rad(np.arange(-180, 180.1, 1.0))
    for F_r, P_d in ((171.0, 3.25e-5), (1000.0, 1.25e-5)):
        b = theory.binned_load_zone(F_r, P_d, 13, K_n, edges, phases=128)
        centres = 0.5 * (edges[1:] + edges[:-1])
        carried = np.nansum(b.mean_load * np.cos(centres)) * np.diff(edges)[0] * 13 / (2 * np.pi)
        assert carried == pytest.approx(F_r, rel=0.01)
        assert 0 < b.psi_l < math.pi / 2 and b.delta_r > P_d / 2


# ----------------------------------------------------------------------------------- rules
def synthetic_run(F_r=300.0, group="CN", scale=1.0, shift=0.0, n=1500):
    """A run whose rollers turn uniformly and carry exactly Harris' loads (times ``scale``,
    turned by ``shift`` [rad]), with the ring displacement Harris gives."""
    P = Params.from_dict({"load": F_r - 7.25 * 9.8, "clearance": group}, variant="engineering")
    Z = 13
    t = np.arange(n) / 10000.0
    beta = 2 * np.pi * np.arange(Z) / Z + P.cage_pure * t[:, None]
    psi = E.load_angle(beta)
    K_n = theory.contact_constant(P.k_i, P.k_o)
    P_i = np.zeros_like(beta)
    delta = np.empty(n)
    for k in range(n):
        zone = theory.harris_load_zone(F_r, P.clearance, Z, K_n, psi=psi[k])
        P_i[k] = scale * zone.load(psi[k] - shift)
        delta[k] = zone.delta_r
    T, R = ("time",), ("time", "roller")
    attrs = {f"param_{k}": (int(v) if isinstance(v, bool) else v) for k, v in P.to_dict().items()}
    zero = np.zeros(n)
    return xr.Dataset({"P_i": (R, P_i), "roller_angle": (R, beta),
                       "spin_speed": (R, np.full_like(beta, P.spin_pure)),
                       "y_i": (T, -delta), "y_o": (T, zero), "x_i": (T, zero), "x_o": (T, zero)},
                      coords={"time": t}, attrs=attrs)


def test_load_zone_of_a_run_that_carries_harris_loads_agrees_and_a_wrong_one_differs():
    ok = E.load_zone(synthetic_run())
    assert float(ok.radial_load) == pytest.approx(300.0)
    top = float(ok.roller_load.max())
    np.testing.assert_allclose(ok.roller_load, ok.harris_roller_load, rtol=0.05, atol=0.03 * top)
    assert ok.roller_load.attrs["units"] == "N" and ok.load_angle.attrs["units"] == "degree"
    assert float(ok.roller_slip_by_angle.max()) == pytest.approx(0.0, abs=1e-9)

    grid = {"variant": ["engineering"], "clearance": [CLEARANCE_GROUPS["CN"]], "load": [300.0 - 71.05],
            "speed": [3000.0]}

    def table(zone):
        ds = zone.expand_dims({k: v for k, v in grid.items()})
        return E.load_zone_table(ds).iloc[0]

    good = table(ok)
    assert (good["delta verdict"], good["peak verdict"], good["spread verdict"]) == ("agrees",) * 3
    assert abs(good["centre, ours [deg]"]) < 0.5
    heavy = table(E.load_zone(synthetic_run(scale=1.3)))
    assert heavy["peak verdict"] == "differs" and heavy["peak dev"] == pytest.approx(0.3, abs=0.03)
    assert heavy["delta verdict"] == "agrees"
    turned = table(E.load_zone(synthetic_run(shift=0.3)))
    assert turned["centre, ours [deg]"] == pytest.approx(math.degrees(0.3), abs=1.0)


def slip_grid(roller, cage):
    """A clearance aggregate of slip rates only, from arrays over (load, speed)."""
    loads, speeds = [10.0, 30.0, 100.0, 300.0], [1000.0, 3000.0, 6000.0]
    coords = {"variant": ["engineering"], "clearance": [1.25e-5, 6.25e-5], "load": loads, "speed": speeds}
    shape = (1, 2, 4, 3)
    return xr.Dataset({"roller_slip_rate": (tuple(coords), np.broadcast_to(roller, shape)),
                       "cage_slip_rate": (tuple(coords), np.broadcast_to(cage, shape))}, coords=coords)


def test_slip_trend_rules():
    loads = np.array([10.0, 30.0, 100.0, 300.0])[:, None]
    speeds = np.array([1000.0, 3000.0, 6000.0])[None, :]
    skidding = slip_grid(1.0 / loads * speeds, 2.0 / loads * speeds)  # falls with load, rises with speed
    t = E.slip_trends(skidding).set_index(["metric", "along"])["verdict"]
    assert set(t.values) == {"holds"}
    ours = slip_grid(np.ones_like(loads) * speeds**-2.0, 1.0 / loads * speeds**-2.0)
    t = E.slip_trends(ours).set_index(["metric", "along"])["verdict"]
    assert t[("cage_slip_rate", "load")] == "holds" and t[("roller_slip_rate", "load")] == "undetermined"
    assert t[("roller_slip_rate", "speed")] == "does not hold"
    k = E.speed_exponent(ours)["exponent"]
    np.testing.assert_allclose(k, -2.0)


def synthetic_defects(amplitude=1.0, floor=0.01):
    """A defects aggregate whose envelope spectra hold one line at each defect's frequency."""
    lines = ["ftf", "bpfo", "bpfi", "bsf", "2bsf"]
    f_line = np.array([20.6, 267.3, 382.7, 136.4, 272.8])
    kinds, widths = ["none", "outer", "inner"], [1e-3, 2e-3]
    freq = np.arange(0, 1500, 0.5)
    spec = np.full((1, 3, 2, freq.size), floor)
    amp = np.full((1, 3, 2, 5, 3), floor)
    peak = np.broadcast_to(f_line[:, None] * np.arange(1, 4), amp.shape).copy()
    for i, kind in enumerate(kinds[1:], start=1):
        k = lines.index(E.DEFECT_LINE[kind])
        spec[0, i, :, np.argmin(np.abs(freq - f_line[k]))] = amplitude
        amp[0, i, :, k, 0] = amplitude
        peak[0, i, :, k, 0] = f_line[k] * 1.001
    L = ("variant", "defect", "defect_width")
    # the healthy signal: a 5 kHz resonance modulated by 1 % at BPFO and at BPFI
    t = np.arange(10000) / 20000.0
    healthy = (1 + 0.01 * np.cos(2 * np.pi * 267.3 * t) + 0.01 * np.cos(2 * np.pi * 382.7 * t)) * np.sin(
        2 * np.pi * 5000 * t)
    dev = (peak / (f_line[:, None] * np.arange(1, 4)) - 1) * 100
    ds = xr.Dataset({
        "envelope_spectrum": (L + ("envelope_frequency",), spec),
        "envelope_amplitude": (L + ("line", "harmonic"), amp),
        "envelope_peak_frequency": (L + ("line", "harmonic"), peak),
        "peak_deviation_kinematic": (L + ("line", "harmonic"), dev),
        "peak_deviation_effective": (L + ("line", "harmonic"), dev),
        "line_frequency_kinematic": (L + ("line",), np.broadcast_to(f_line, (1, 3, 2, 5))),
        "line_frequency_effective": (L + ("line",), np.broadcast_to(f_line, (1, 3, 2, 5))),
        "envelope_resolution": (L, np.full((1, 3, 2), 2.0)),
        "envelope_band_low": (L, np.full((1, 3, 2), 4000.0)),
        "envelope_band_high": (L, np.full((1, 3, 2), 6000.0)),
        "ax_o": (L + ("time",), np.broadcast_to(healthy, (1, 3, 2, t.size))),
        "kurtosis": (L + ("signal",), np.full((1, 3, 2, 1), 3.0)),
    }, coords={"variant": ["engineering"], "defect": kinds, "defect_width": widths, "line": lines,
               "harmonic": [1, 2, 3], "envelope_frequency": freq, "signal": ["ax_o"], "time": t})
    ds["line_prominence"] = xr.DataArray(
        [[[[E.prominence(spec[0, i, j], freq, f, amp[0, i, j, k, 0]) for k, f in enumerate(f_line)]
           for j in range(2)] for i in range(3)]], dims=L + ("line",))
    return ds


def test_defect_frequency_table_and_prominence_rule():
    df = E.defect_frequencies(synthetic_defects())
    assert list(df["defect"]) == ["outer", "outer", "inner", "inner"]
    assert list(df["line"]) == ["BPFO", "BPFO", "BPFI", "BPFI"]
    np.testing.assert_allclose(df["vs effective [%]"], 0.1)
    np.testing.assert_allclose(df["healthy amplitude"], 0.01, rtol=0.2)  # read in the same band
    assert set(df["verdict"]) == {"stands out"} and (df["contrast"] > 50).all()
    buried = E.defect_frequencies(synthetic_defects(amplitude=0.02))
    assert set(buried["verdict"]) == {"buried"} and (buried["contrast"] < E.CONTRAST).all()


def test_report_sections_render_without_missing_numbers():
    ds = synthetic_defects()
    text = "\n".join(sections({"defects": ds}, 8))
    assert text.startswith("## 8. Beyond the paper: local defects")
    assert "+0.100 %" in text and "stands out" in text and "nan" not in text.lower()
    assert sections({}, 8) == []


# ----------------------------------------------------------------------------------- real runs
@pytest.fixture(scope="module")
def tiny_studies(tmp_path_factory):
    """Both studies, two cases each, short runs, aggregated as the workflow does."""
    from bearstudy import write_result
    from bearstudy.aggregate import aggregate
    from bearstudy.runner import run_case

    root = tmp_path_factory.mktemp("engineering")
    clearance = {"solver": TINY, "grid": {"clearance": ["C2", "C4"], "load": [300], "speed": [3000]}}
    defects = {"solver": {**TINY, "duration": 0.04}, "base": {"load": 200, "defect_depth": 2e-4},
               "grid": {"defect": ["none", "outer"], "defect_width": [1e-3]}}
    p = plan(config(clearance=clearance, defects=defects))
    out = {}
    for name in ("clearance", "defects"):
        paths = {}
        for cname, case in p[name].cases.items():
            paths[cname] = str(root / "runs" / name / f"{cname}.zarr")
            write_result(run_case(case), paths[cname])
        out[name] = root / f"{name}.zarr"
        write_result(aggregate(p[name], paths), out[name])
    return out


def test_aggregates_have_the_grid_units_and_the_extras(tiny_studies):
    from bearstudy import open_result

    cl = open_result(tiny_studies["clearance"])
    assert cl.roller_load.dims == ("variant", "clearance", "load", "speed", "load_angle")
    assert list(cl.clearance_group.values) == ["C2", "C4"]
    assert cl.clearance.attrs["units"] == "m" and cl.load_angle.attrs["units"] == "degree"
    for name in ("roller_load", "harris_roller_load", "loaded_share", "roller_slip_by_angle", "ring_approach",
                 "harris_ring_approach", "radial_load", "cage_slip_rate", "ptp"):
        assert cl[name].attrs["units"] and cl[name].attrs["long_name"], name
    assert float(cl.radial_load.max()) == pytest.approx(300 + 7.25 * 9.8)
    assert np.all(cl.roller_load.sel(load_angle=slice(90, 180)).values == 0)  # nothing above the shaft
    assert float(cl.roller_load.max()) > 0.5 * 371
    de = open_result(tiny_studies["defects"])
    assert de.envelope_amplitude.dims == ("variant", "defect", "defect_width", "line", "harmonic")
    assert de.envelope_spectrum.dims[-1] == "envelope_frequency"
    assert de.envelope_spectrum.attrs["units"] == "m s-2"
    assert float(de.envelope_frequency.max()) <= E.SPECTRUM_MAX
    assert list(de.defect.values) == ["none", "outer"] and de.defect_width.attrs["units"] == "m"
    assert float(de.kurtosis.sel(defect="outer", signal="ax_o").squeeze()) > float(
        de.kurtosis.sel(defect="none", signal="ax_o").squeeze())
    text = "\n".join(sections({"clearance": cl, "defects": de}, 8))
    assert "## 8. Beyond the paper: clearance" in text and "## 9. Beyond the paper: local defects" in text
    assert "nan" not in text.lower()


def readme_line() -> str:
    """The README's line that loads the defects data set (the code line after its marker)."""
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- defects-dataset-line -->")[1].split("```python")[1].split("```")[0]
    lines = [ln for ln in block.strip().splitlines() if ln and not ln.startswith(("#", "import"))]
    assert len(lines) == 1, lines
    return lines[0]


def test_readme_line_loads_signals_and_labels(tiny_studies, tmp_path, monkeypatch):
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "defects.zarr").symlink_to(tiny_studies["defects"])
    monkeypatch.chdir(tmp_path)
    scope = {"xr": xr}
    exec(readme_line(), scope)
    df = scope["df"]
    assert isinstance(df, pd.DataFrame) and df.shape == (2, 1500)
    assert list(df.index.names) == ["variant", "defect", "defect_width"]
    assert [k for _, k, _ in df.index] == ["none", "outer"]
    signals = df.to_numpy()
    ds = xr.open_zarr(tiny_studies["defects"])
    np.testing.assert_array_equal(signals[1], ds.ax_o.sel(defect="outer").squeeze().values)
