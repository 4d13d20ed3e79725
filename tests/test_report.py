"""The comparisons with the paper (verdicts and tables as DataFrames) on synthetic datasets whose
verdicts are known, and the report that renders them."""

import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from bearstudy import comparisons as C
from bearstudy import paper
from bearstudy.comparisons import deviation, relative_range, table_mass, trend_verdict
from bearstudy.report import build_report


def grid(f):
    load = np.array([5.0, 10, 20, 50])
    speed = np.array([1000.0, 2000, 3000, 4000])
    values = f(load[:, None], speed[None, :])
    return xr.DataArray(values, coords={"load": load, "speed": speed}, dims=("load", "speed"))


def test_trend_verdicts():
    rising = grid(lambda lo, s: s * (1 + 0.001 * lo))
    assert trend_verdict(rising, "speed", +1)[0] == "holds"
    assert trend_verdict(rising, "speed", -1)[0] == "does not hold"
    assert trend_verdict(rising, "load", 0)[0] == "holds"  # spans 4.5 % of the mean: little
    steep = grid(lambda lo, s: lo**2 + 0 * s)
    assert trend_verdict(steep, "load", 0)[0] == "does not hold"
    assert relative_range(steep, "load") > relative_range(steep, "speed") == 0
    noisy = grid(lambda lo, s: np.sin(7 * s + lo))
    assert trend_verdict(noisy, "speed", +1)[0] in ("does not hold", "holds")
    with_nan = rising.where(rising.speed < 3000)
    assert trend_verdict(with_nan, "speed", +1)[0] == "undetermined"


def test_deviation():
    assert deviation(110.0, 100.0) == "+10.0 % (x1.1)"
    assert deviation(float("nan"), 100.0) == "n/a"


def test_table_mass_decrease():
    m = np.array([5.0, 10.0, 15.0])
    ptp = 600.0 / m
    ds = xr.Dataset(
        {"ptp": (("variant", "m_out", "signal"), ptp[None, :, None]),
         "rms": (("variant", "m_out", "signal"), 0.1 * ptp[None, :, None])},
        coords={"variant": ["consistent"], "m_out": m, "signal": ["ax_o"]})
    df = table_mass(ds, "m_out", "ax_o", paper.TABLE2, paper.TABLE2_DECREASE)
    assert df["PTP, the paper"].tolist()[:3] == [133.6, 66.4, 44.2]
    assert df["PTP, ours consistent"].iloc[-1] == pytest.approx(100 * (1 - 5 / 15))
    assert df["PTP, the paper"].iloc[-1] == 66.9


def study(dims, f, variants=("consistent", "paper"), diverged=None):
    """A synthetic aggregate: ptp, rms, ... = f(grid point) for every signal and variant."""
    coords = {"variant": list(variants), **dims, "signal": ["ax_o", "ay_o", "ax_i", "ay_i"]}
    shape = [len(v) for v in coords.values()]
    mesh = np.meshgrid(*[np.asarray(v, dtype=float) for v in dims.values()], indexing="ij")
    base = f(*mesh) if dims else np.asarray(f())
    values = np.broadcast_to(base[None, ..., None], shape).copy()
    data = {m: (tuple(coords), values * k) for k, m in ((1.0, "ptp"), (0.2, "rms"), (0.15, "rm"))}
    data["kurtosis"] = (tuple(coords), 3.0 + 0 * values)
    scalar = values[..., 0]
    for m in ("roller_slip_rate", "cage_slip_rate", "roller_displacement"):
        data[m] = (tuple(coords)[:-1], scalar)
    flags = np.zeros(shape[:-1], np.int8) if diverged is None else diverged
    data["diverged"] = (tuple(coords)[:-1], flags)
    data["failure_time"] = (tuple(coords)[:-1], np.where(flags, 0.01, np.nan))
    return xr.Dataset(data, coords=coords, attrs={"failures": "{}"})


def test_trends_and_conclusions_are_dataframes_with_verdicts():
    ls = study({"load": [5.0, 10, 20, 50], "speed": [1000.0, 2000, 3000, 4500]},
               lambda lo, s: s * (1 + lo / 10))  # grows with both, more along speed
    table = C.trends(ls)
    assert set(table["verdict"]) <= {C.HOLDS, C.FAILS, C.UNDETERMINED}
    by = table.set_index(["variant", "metric", "kind"])["verdict"]
    assert by[("consistent", "ptp", "speed")] == C.HOLDS and by[("paper", "ptp", "load")] == C.HOLDS
    assert by[("consistent", "cage_slip_rate", "load")] == C.FAILS  # the paper: decreases
    assert len(table) == 2 * (len(paper.TRENDS) + len(paper.DOMINANCE))
    grav = study({"gravity": [0.2, 1.0, 5.0]}, lambda g: 1 + (g - 1) ** 2)  # 1 g smallest
    det = C.gravity_deterioration(grav)
    assert (det["1 g smallest"] == C.HOLDS).all() and det["max x [%]"].iloc[0] == pytest.approx(1600)
    mass = {"mass_out": study({"m_out": [5.0, 10.0]}, lambda m: 600 / m),
            "mass_in": study({"m_in": [5.0, 10.0]}, lambda m: 600 / m)}
    concl = C.conclusions(grav, table, mass).set_index(["conclusion", "variant"])["verdict"]
    assert concl[(C.CONCLUSIONS[1], "consistent")] == C.HOLDS
    assert concl[(C.CONCLUSIONS[4], "paper")] == C.HOLDS
    flags = np.zeros((2, 3), np.int8)
    flags[1, 0] = 1
    diverged = study({"gravity": [0.2, 1.0, 5.0]}, lambda g: 1 + (g - 1) ** 2, diverged=flags)
    concl = C.conclusions(diverged, table, mass).set_index(["conclusion", "variant"])["verdict"]
    assert concl[(C.CONCLUSIONS[1], "paper")] == C.UNDETERMINED
    assert concl[(C.CONCLUSIONS[1], "consistent")] == C.HOLDS


def test_causes_and_failures_tables():
    sim = paper.VALIDATION_PTP["simulated"]
    ptp = np.array([[sim["x"], sim["y"], 1, 1], [1.0, 1.0, 1, 1], [np.nan] * 4])
    causes = xr.Dataset(
        {"ptp": (("cause", "signal"), ptp), "diverged": ("cause", np.array([0, 0, 1], np.int8)),
         "failure_time": ("cause", [np.nan, np.nan, 0.02]), "description": ("cause", ["a", "b", "c"])},
        coords={"cause": ["same", "small", "broke"], "signal": ["ax_o", "ay_o", "ax_i", "ay_i"]},
        attrs={"failures": json.dumps({"broke": "step budget spent"})})
    df = C.causes_table(causes)
    assert df["verdict"].tolist() == ["explains the gap", "does not explain it", "diverged"]
    assert df["paper/ours x"].iloc[1] == pytest.approx(sim["x"])
    fails = C.failures({"causes": causes})
    assert fails.to_dict("records") == [{"study": "causes", "case": "broke", "failure": "step budget spent"}]
    assert C.failures({}).empty


def test_report_renders_every_section_from_the_tables():
    grid = {"load": [5.0, 10, 20], "speed": [1000.0, 2000, 3000]}
    studies = {"validation": study({}, lambda: 50.0), "gravity": study({"gravity": [0.2, 1.0, 5.0]},
                                                                      lambda g: 1 + (g - 1) ** 2),
               "load_speed": study(grid, lambda lo, s: s * (1 + lo / 10)),
               "mass_out": study({"m_out": [5.0, 10.0, 15.0]}, lambda m: 600 / m),
               "mass_in": study({"m_in": [5.0, 10.0, 15.0]}, lambda m: 600 / m)}
    text = build_report(studies)
    for heading in ("## 1. Sect 3", "## 2. Sect 4.1", "## 3. Sect 4.2", "## 4. Sect 4.3",
                    "## 5. Conclusions", "## 6. Magnitudes", "## 7. Runs that diverged"):
        assert heading in text
    assert "None: every run finished." in text and "**holds**" in text
    assert f"x{sim_gap():.3g}" in text  # the gap paper/ours of the validation PTP


def sim_gap():
    return paper.VALIDATION_PTP["simulated"]["x"] / 50.0


def test_presentation_modules_load_neither_the_planner_nor_numba():
    code = ("import sys, bearstudy.report, bearstudy.comparisons, bearstudy.studies, bearstudy.plots; "
            "print(sorted(m for m in ('numba', 'bearstudy.plans', 'bearstudy.kernels') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
