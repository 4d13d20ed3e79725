"""Issue 20's fixed rules (bearstudy.fit) on constructed inputs whose answer is known: the
member levels and bands, the resolution by bands, and the reading chosen by fit."""
import json
import math

import numpy as np
import pytest
import xarray as xr

from bearstudy import fit as F
from bearstudy import paper


def test_member_levels_take_each_members_median_over_the_span():
    windows = np.round(np.arange(0.0, 2.5, 0.1), 10)
    values = np.vstack([np.where(windows >= 1.2, 10.0 + k, 1.0) for k in range(3)])
    values[1, windows >= 2.0] = 100.0  # member 1: 8 windows at 11, 5 at 100 -> median 11
    np.testing.assert_allclose(F.member_levels(values, windows, (1.2, 2.5)), [10.0, 11.0, 12.0])
    np.testing.assert_allclose(F.member_levels(values, windows, (0.0, 1.0)), [1.0, 1.0, 1.0])
    assert np.isnan(F.member_levels(values, windows, (3.0, 4.0))).all()


def test_band_is_median_and_10_90_percentiles_of_the_finite_members():
    m, lo, hi = F.band([np.nan, *range(1, 12)])
    assert (m, lo, hi) == (6.0, 2.0, 10.0)
    assert all(math.isnan(x) for x in F.band([np.nan]))


@pytest.mark.parametrize("a, b, overlap, close", [
    ((10, 8, 12), (11, 9, 13), True, True),      # overlap, gap 1 <= width 4
    ((10, 9, 11), (20, 19, 21), False, False),   # apart
    ((10, 9, 30), (29, 28.5, 29.5), True, False),  # overlap, but gap 19 > mean width 11
    ((10, 10, 10), (10, 10, 10), True, True),    # deterministic and equal
    ((10, 10, 10), (10.1, 10.1, 10.1), False, False),  # deterministic and different
])
def test_bands_agree(a, b, overlap, close):
    got = F.bands_agree(a, b)
    width = 0.5 * ((a[2] - a[1]) + (b[2] - b[1]))
    assert got["overlap"] is overlap
    assert got["medians agree"] is (abs(a[0] - b[0]) <= width + 1e-12)
    assert got["agree"] is (overlap and got["medians agree"])
    assert got["medians agree"] is close
    assert not F.bands_agree((np.nan, 1, 2), b)["agree"]


def test_compare_settings_finds_the_first_disagreeing_window():
    rng = np.random.default_rng(0)
    windows = np.round(np.arange(0.0, 2.5, 0.1), 10)
    a = 50 + rng.normal(0, 5, (8, windows.size))
    b = 50 + rng.normal(0, 5, (8, windows.size))
    rows = {r["span"]: r for r in F.compare_settings(a, b, windows)}
    assert rows["1.2-2.5 s"]["windows"] == 13 and rows["1.2-2.5 s"]["resolved"]
    b[:, windows >= 2.0 - 1e-9] *= 2.0  # the second setting's level doubles from 2.0 s
    rows = {r["span"]: r for r in F.compare_settings(a, b, windows)}
    assert rows["1.0-1.8 s"]["resolved"] and not rows["1.9-2.5 s"]["resolved"]
    assert rows["1.2-2.5 s"]["first disagreeing [s]"] == pytest.approx(2.0)
    assert rows["1.2-2.5 s"]["windows agreeing"] == 8


def _levels(factor: float, spread: float = 0.05) -> dict[str, tuple]:
    """Every target at factor x the paper's number, with a relative band of +-spread."""
    return {t.key: (factor * t.paper, factor * t.paper * (1 - spread), factor * t.paper * (1 + spread))
            for t in F.TARGETS}


def test_targets_are_the_papers_numbers():
    keys = {t.key: t for t in F.TARGETS}
    assert keys["sect3 ptp x"].paper == paper.VALIDATION_PTP["simulated"]["x"]
    assert keys["table2 ptp 5"].paper == paper.TABLE2[5.0][0] and keys["table2 ptp 5"].signal == "ax_o"
    assert keys["table3 rms 15"].paper == paper.TABLE3[15.0][1] and keys["table3 rms 15"].signal == "ax_i"
    assert len(F.TARGETS) == 2 + 6 + 6


def test_score_is_the_mean_log_distance_with_its_band():
    s = F.score(_levels(2.0, spread=0.0))
    assert s["score"] == pytest.approx(math.log(2.0)) and s["score lo"] == pytest.approx(math.log(2.0))
    s = F.score(_levels(1.0, spread=0.1))  # every band holds the paper's number
    assert s["score"] == pytest.approx(0.0, abs=1e-12) and s["score lo"] == 0.0
    assert s["score hi"] == pytest.approx(max(abs(math.log(0.9)), math.log(1.1)))
    half = {**_levels(1.0, 0.0), "sect3 ptp x": (paper.VALIDATION_PTP["simulated"]["x"] * math.e,) * 3}
    assert F.score(half)["score"] == pytest.approx(1.0 / len(F.TARGETS))


def test_the_best_fit_wins_over_fewer_readings_when_the_bands_are_apart():
    cases = {"only_beta": {"readings": "beta", "levels": _levels(0.5)},           # x2 low
             "pair_beta_inertia": {"readings": "beta+roller_inertia", "levels": _levels(1.1)}}
    chosen, why, rows = F.choose_by_fit(cases)
    assert chosen == "pair_beta_inertia" and "lowest" in why
    assert [r["tied with best"] for r in rows] == [False, True]


def test_parsimony_breaks_a_tie_within_the_bands():
    cases = {"pair_beta_inertia": {"readings": "beta+roller_inertia", "levels": _levels(1.0, 0.3)},
             "only_beta": {"readings": "beta", "levels": _levels(0.9, 0.3)}}  # worse, but tied
    chosen, why, rows = F.choose_by_fit(cases)
    assert chosen == "only_beta" and "fewer printed readings" in why
    assert all(r["tied with best"] for r in rows)


def test_a_number_one_case_lacks_is_dropped_for_all():
    lv = _levels(1.0, 0.0)
    short = {k: v for k, v in lv.items() if not k.startswith("table3")}
    bad = {**lv, "sect3 ptp y": (2.0 * paper.VALIDATION_PTP["simulated"]["y"],) * 3}
    chosen, why, rows = F.choose_by_fit({"a": {"readings": "beta", "levels": bad},
                                         "b": {"readings": "beta", "levels": short}})
    assert rows[0]["numbers"] == rows[1]["numbers"] and len(rows[0]["numbers"]) == 8
    assert chosen == "b" and "table3 ptp 5" in why
    with pytest.raises(ValueError, match="no number"):
        F.choose_by_fit({"a": {"readings": "", "levels": {}}})


def _ensemble(levels: dict[str, float], members: int = 8) -> xr.Dataset:
    """A results/ensemble.zarr-like store: case -> constant PTP level from 1.0 s (x, y)."""
    windows = np.round(np.arange(0.0, 2.5, 0.1), 10)
    rng = np.random.default_rng(1)
    cases = list(levels)
    ptp = np.empty((len(cases), members, 2, windows.size))
    for i, c in enumerate(cases):
        ptp[i] = np.where(windows >= 1.0, levels[c], 0.3) * (1 + 0.02 * rng.standard_normal((members, 2, 1)))
    return xr.Dataset({"ptp": (("case", "member", "signal", "window"), ptp),
                       "rms": (("case", "member", "signal", "window"), ptp / 5)},
                      coords={"case": cases, "signal": ["ax_o", "ay_o"], "window": windows,
                              "base": ("case", [c.split("__")[0] for c in cases]),
                              "setting_name": ("case", [c.split("__")[1] for c in cases]),
                              "readings": ("case", ["beta" if c.startswith("only") else "beta+roller_inertia"
                                                    for c in cases])})


def test_from_the_stores_the_resolution_and_the_fit():
    ens = _ensemble({"only_beta__rk4": 50.0, "only_beta__dop853": 51.0,
                     "pair_beta_inertia__rk4": 90.0, "pair_beta_inertia__dop853": 180.0})
    rows = F.resolution_by_bands(ens)
    res = {(r["case"], r["signal"], r["metric"], r["span"]): r["resolved"] for r in rows}
    assert res[("only_beta", "ax_o", "ptp", "1.2-2.5 s")]
    assert not res[("pair_beta_inertia", "ax_o", "ptp", "1.2-2.5 s")]
    inputs = F.fit_inputs(ens)
    assert set(inputs["only_beta"]["levels"]) == {"sect3 ptp x", "sect3 ptp y"}
    m, lo, hi = inputs["only_beta"]["levels"]["sect3 ptp x"]
    assert lo < m < hi and 45 < m < 56  # 16 members of both settings pooled
    chosen, why, _ = F.choose_by_fit(inputs)
    # the pair's pooled band (90-180, unresolved) is so wide that its score band reaches
    # only_beta's: a tie within the bands, and parsimony picks only_beta
    assert chosen == "only_beta" and "fewer printed readings" in why
    ens = _ensemble({"only_beta__rk4": 50.0, "only_beta__dop853": 51.0,
                     "pair_beta_inertia__rk4": 90.0, "pair_beta_inertia__dop853": 95.0})
    chosen, why, _ = F.choose_by_fit(F.fit_inputs(ens))
    assert chosen == "pair_beta_inertia" and "lowest" in why  # resolved and closer: the fit wins


def _under(factors: dict[str, float], members: int = 4) -> xr.Dataset:
    """A results/ensemble_under.zarr-like store: per holding case the Tables' points at factor x
    the paper's PTP and RMS, and gravity 1 and 5 at 100 and 300 m s-2, from 1.0 s."""
    windows = np.round(np.arange(0.0, 2.5, 0.1), 10)
    signals = ["ax_o", "ay_o", "ax_i", "ay_i"]
    rng = np.random.default_rng(2)
    labels, base, field, value, ptp, rms = [], [], [], [], [], []
    for c, f in factors.items():
        points = [("m_out", m, 0, v) for m, v in paper.TABLE2.items()]
        points += [("m_in", m, 2, v) for m, v in paper.TABLE3.items()]
        points += [("gravity", 1.0, 0, (100.0, 20.0)), ("gravity", 5.0, 0, (300.0, 60.0))]
        for key, v, s, (p, r) in points:
            labels.append(f"{c}__{key}{v:g}")
            base.append(c)
            field.append(key)
            value.append(float(v))
            noise = 1 + 0.01 * rng.standard_normal((members, len(signals), 1))
            a = np.ones((members, len(signals), windows.size))
            a[:, s] = np.where(windows >= 1.0, f * p, 0.3)
            b = np.ones_like(a)
            b[:, s] = np.where(windows >= 1.0, f * r, 0.1)
            ptp.append(a * noise)
            rms.append(b * noise)
    return xr.Dataset({"ptp": (("case", "member", "signal", "window"), np.array(ptp)),
                       "rms": (("case", "member", "signal", "window"), np.array(rms))},
                      coords={"case": labels, "signal": signals, "window": windows, "base": ("case", base),
                              "field": ("case", field), "value": ("case", value)})


def test_the_report_section_shows_the_chosen_reading_and_what_it_reproduces():
    from bearstudy import report_ensemble as R

    sim = paper.VALIDATION_PTP["simulated"]
    ens = _ensemble({"only_beta__rk4": 50.0, "only_beta__dop853": 51.0,
                     "pair_beta_inertia__rk4": 0.5 * (sim["x"] + sim["y"]),
                     "pair_beta_inertia__dop853": 0.5 * (sim["x"] + sim["y"])})
    ens.attrs.update(window_length=0.1, claim_span="[1.2, 2.5]", ensemble_members=8)
    ens = ens.assign_coords(setting=("case", ['{"method": "rk4", "h": 8e-08}', '{"method": "dop853", '
                                              '"rtol": 1e-07, "max_step": 1.25e-06}'] * 2))
    text = "\n".join(R.section({"ensemble": ens, "ensemble_under": _under({"only_beta": 0.5,
                                                                           "pair_beta_inertia": 1.0})}))
    assert "The reading chosen by fit: `pair_beta_inertia`" in text
    assert "RK4 h = 0.08 us" in text and "dop853 rtol 1e-07, max_step 1.25 us" in text
    reproduced, missed = (line for line in text.splitlines() if line.startswith(("Under `", "Not within")))
    assert "Table 2 PTP ax_o at 5 kg" in reproduced and "Table 3's PTP decrease" in reproduced
    ours = float(missed.split("Sect 4.1's largest PTP deterioration (24.1 %; ours ")[1].split()[0])
    assert ours == pytest.approx(200.0, rel=0.1)  # 100 -> 300 m s-2 at 1 -> 5 g: +200 %
    assert "| Sect 3 (simulated): PTP ax_o" in text and "scored on 14 numbers" in text
    assert "**Resolution by bands**" in text and "resolved (13/13)" in text
    assert R.section({}) [1].startswith("No ensembles were run")


def test_gravity_deterioration_and_mass_decrease_bands():
    from bearstudy import report_ensemble as R

    g = R.gravity_deterioration({1.0: (10.0, 9.0, 11.0), 5.0: (12.0, 12.0, 12.0), 0.2: (10.5, 10.5, 10.5)})
    assert g[0] == pytest.approx(20.0) and g[1] == pytest.approx(100 * (12 - 11) / 11)
    assert g[2] == pytest.approx(100 * (12 - 9) / 9)
    assert all(math.isnan(x) for x in R.gravity_deterioration({5.0: (1, 1, 1)}))
    d = R.mass_decrease({"table2 ptp 5": (100.0, 100.0, 100.0), "table2 ptp 15": (40.0, 30.0, 50.0)}, "m_out")
    assert d == pytest.approx((-60.0, -70.0, -50.0))


def test_a_gravity_grid_without_1g_takes_1g_from_the_main_ensemble_at_its_own_setting():
    """The config's gravity grid is [0.2, 5]: the 1 g level of Sect 4.1's deterioration is the main
    ensemble's at the under-grid's setting (never the other setting's)."""
    from bearstudy import report_ensemble as R

    ens = _ensemble({"only_beta__rk4": 100.0, "only_beta__dop853": 150.0})
    ens.attrs["case_params"] = json.dumps({c: {"gravity": 1} for c in ens.case.values})
    under = _under({"only_beta": 1.0})
    under = under.sel(case=[c for c in under.case.values if c != "only_beta__gravity1"])
    span = (1.2, 2.5)
    assert 1.0 not in R.gravity_levels(under, "only_beta", span, ens)  # the grid has no setting name
    under = under.assign_coords(setting_name=("case", ["rk4"] * under.sizes["case"]))
    levels = R.gravity_levels(under, "only_beta", span, ens)
    assert levels[1.0][0] == pytest.approx(100.0, rel=0.05)  # rk4's 100, not dop853's 150
    assert R.gravity_deterioration(levels)[0] == pytest.approx(200.0, rel=0.1)  # 100 -> 300 at 5 g
    assert R.gravity_levels(under, "only_beta", span) == {5.0: levels[5.0]}  # no ensemble: no 1 g
    ens.attrs["case_params"] = json.dumps({c: {"gravity": 2} for c in ens.case.values})
    assert 1.0 not in R.gravity_levels(under, "only_beta", span, ens)  # its base is not at 1 g


def test_fig4s_ensemble_bars_put_the_chosen_reading_first_with_its_readings():
    from bearstudy import plots

    ens = _ensemble({"only_beta__rk4": 50.0, "only_beta__dop853": 51.0,
                     "pair_beta_inertia__rk4": 90.0, "pair_beta_inertia__dop853": 95.0})
    rows = plots.ensemble_ptp_rows(ens)
    first, second = rows
    assert first.startswith("ensemble pair_beta_inertia (beta+roller_inertia, chosen by fit), 1.2-2.5 s")
    assert second.startswith("ensemble only_beta (beta)")
    med, lo, hi = rows[first]
    assert lo[0] < med[0] < hi[0] and 88 < med[0] < 97
