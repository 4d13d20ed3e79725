"""Modal analysis (bearstudy.modes): the FD Jacobian on known linear systems, the stability
functions against closed forms, the model's pedestal and pocket modes against their formulas,
and decision (g) of docs/model.md: the collective cage-pocket mode's growth rate from the
eigenvalues, confirmed by a time run at a setting that does not damp it."""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

from bearstudy import ParameterError, Params
from bearstudy.modes import (
    add_cli,
    amplification,
    campbell,
    collective_pocket_growth,
    damping_table,
    fd_jacobian,
    find_mode,
    load_peak_time,
    modes,
    run_cli,
    stability_function,
)

P0 = Params()
Z = P0.Z


def test_fd_jacobian_reproduces_a_damped_oscillator():
    w0, zeta = 2 * math.pi * 1000.0, 0.05

    def f(t, y):
        return np.array([y[1], -w0**2 * y[0] - 2 * zeta * w0 * y[1]])

    J = fd_jacobian(f, 0.0, np.array([1e-3, 2.0]), np.array([1e-6, 1e-3]))
    lam = np.sort_complex(np.linalg.eigvals(J))
    exact = np.sort_complex(np.array([-zeta * w0 + s * 1j * w0 * math.sqrt(1 - zeta**2) for s in (-1, 1)]))
    np.testing.assert_allclose(lam, exact, rtol=1e-7)


def test_pedestal_mode_in_isolation():
    """With the inner contacts made negligible (k_i = 1e-3) the outer ring hangs on its pedestal
    (k, c) carrying the rollers: damped frequency sqrt(k/m - (c/2m)^2)/2pi, decay c/2m, with m the
    outer ring + pedestal mass m_out (the rollers add Z m/2 = 0.17 %)."""
    table = modes(k_i=1e-3)
    ped = table[table["label"] == "outer ring/pedestal"]
    assert len(ped) == 2  # x and y
    sigma = P0.c / (2 * P0.m_out)
    f = math.sqrt(P0.k / P0.m_out - sigma**2) / (2 * math.pi)  # 232.6 Hz
    np.testing.assert_allclose(ped["frequency"], f, rtol=0.01)
    np.testing.assert_allclose(-ped["growth_rate"], sigma, rtol=0.01)
    # Eq 24 as printed (Gamma_o = d_j): no contact force depends on the outer ring's position,
    # so its mode is the pedestal's own, with the bearing loaded (at the load peak)
    printed = modes(outer_contact="paper", t=load_peak_time(P0))
    ped = printed[printed["label"] == "outer ring/pedestal"]
    assert len(ped) == 2
    np.testing.assert_allclose(ped["frequency"], f, rtol=1e-3)
    np.testing.assert_allclose(-ped["growth_rate"], sigma, rtol=1e-3)


def test_loaded_bearing_carries_the_shaft_with_the_pedestal():
    """Measured: the model has no mode at the pedestal's own sqrt(k/m_out)/2pi = 233.5 Hz.  The
    shaft has no support but the bearing (Eq 25), so under load the loaded contacts (~1e9 N/m)
    tie it to the outer ring, and shaft and pedestal move together on the pedestal spring:
    sqrt(k/(m_in + m_out))/2pi, decay c/2(m_in + m_out)."""
    table = modes(t=load_peak_time(P0))
    both = table[table["label"] == "rings in phase"]
    assert len(both) == 2
    m = P0.m_in + P0.m_out
    sigma = P0.c / (2 * m)
    np.testing.assert_allclose(both["frequency"], math.sqrt(P0.k / m - sigma**2) / (2 * math.pi), rtol=0.01)
    np.testing.assert_allclose(-both["growth_rate"], sigma, rtol=0.01)
    assert not ((table["frequency"] - math.sqrt(P0.k / P0.m_out) / (2 * math.pi)).abs() < 10).any()


def test_pocket_modes_match_their_closed_forms():
    """Eq 2 with the cage held: w'' = -(k_c/m) (w - phi_c), 37.2 kHz, one per roller.  All
    rollers in phase against the cage (Eq 27 adds Z k_c r_m^2 / I_c): 124.6 kHz."""
    table = modes()
    single = table[table["label"] == "pocket"]
    assert len(single) == Z - 1  # the Z-th combination is the collective mode
    np.testing.assert_allclose(single["frequency"], math.sqrt(P0.k_c / P0.m) / (2 * math.pi), rtol=1e-3)
    coll = table[table["label"] == "pocket (collective)"]
    assert len(coll) == 1
    w2 = P0.k_c / P0.m + Z * P0.k_c * P0.r_m**2 / P0.I_c
    np.testing.assert_allclose(coll["frequency"], math.sqrt(w2) / (2 * math.pi), rtol=1e-3)
    assert (table["label"] == "rigid/phase").sum() >= Z  # the spin angles: no force depends on them


def test_eigenvalues_do_not_depend_on_the_difference_step():
    base = find_mode(modes(), "pocket (collective)")
    for eps in (1e-5, 1e-7):
        other = find_mode(modes(eps=eps), "pocket (collective)")
        assert other["frequency"] == pytest.approx(base["frequency"], rel=1e-6)
        assert other["growth_rate"] == pytest.approx(base["growth_rate"], rel=0.01)


def test_stability_functions_match_closed_forms():
    z = np.array([0.3, -0.7 + 0.2j, 1.0, 2j, -2.5 + 1j])
    rk4 = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    np.testing.assert_allclose(stability_function("rk4")(z), rk4, rtol=1e-13)
    # Dormand-Prince 5(4): 1 + z + ... + z^5/120 + z^6/600 (Hairer, Norsett & Wanner I, Sect II.5)
    dp5 = rk4 + z**5 / 120 + z**6 / 600
    np.testing.assert_allclose(stability_function("dp54")(z), dp5, rtol=1e-12)
    R8 = stability_function("dop853")
    assert abs(R8(-3.0)) < 1 and abs(R8(4.5j)) < 1  # inside the stability region
    assert abs(R8(-6.5)) > 1  # outside it (the real interval ends near -6.0)
    err = [abs(R8(x) - np.exp(x)) for x in (0.25, 0.5)]
    assert math.log2(err[1] / err[0]) == pytest.approx(9.0, abs=0.5)  # order 8: error ~ z^9
    lam = np.array([-10.0 + 7.8e5j])
    assert amplification("rk4", 1e-6, lam)[0] == pytest.approx(abs(stability_function("rk4")(1e-6 * lam))[0])
    with pytest.raises(ParameterError, match="method"):
        stability_function("euler")


def test_damping_table_flags_a_coarse_fixed_step():
    """RK4 at h = 1 us leaves 23 % of the 124.6 kHz collective pocket mode after 1 ms, where the
    model leaves 99.9 %: artificial damping.  At h = 0.11 us it leaves > 99 %."""
    out = damping_table(variants=("consistent",), settings=(("rk4", "h = 1 us", {"h": 1e-6}),
                                                            ("rk4", "h = 0.11 us", {"h": 1.1e-7})),
                        duration=0.005, progress=False)
    coll = out[(out["mode"] == "pocket (collective)") & (out["point"] == "start")].set_index("setting")
    assert coll.loc["h = 1 us", "h_mean"] == pytest.approx(1e-6)
    assert coll.loc["h = 1 us", "artificial"] and coll.loc["h = 1 us", "left"] < 0.5
    assert not coll.loc["h = 0.11 us", "artificial"] and coll.loc["h = 0.11 us", "left"] > 0.99
    assert (coll["model_left"] > 0.99).all()


@pytest.mark.parametrize("slip_speed, grows", [("roller", False), ("cage", True)])
def test_collective_pocket_mode_growth_rate_decision_g(slip_speed, grows):
    """(g) With the cage speed in Eqs 14/20 (as printed) the collective cage-pocket mode grows
    (frozen sigma +6.8 1/s at t = 0, +45 1/s at the load peak); with the roller's own speed it
    decays (-0.67 and -4.4 1/s).  A time run at a setting that resolves the mode grows or decays
    at the load-period mean of the frozen growth rates, within 20 %."""
    g = collective_pocket_growth(Params(slip_speed=slip_speed))
    assert g["h_mean"] <= 1e-6  # |R|^n > 0.9998 over the run: the integrator does not damp it
    assert (g["at_start"] > 0) == grows and (g["at_peak"] > 0) == grows and (g["frozen_mean"] > 0) == grows
    assert g["measured"] == pytest.approx(g["frozen_mean"], rel=0.2), g


def test_campbell_dataset_and_figure():
    from matplotlib.figure import Figure

    from bearstudy.plots_modes import campbell_figure

    ds = campbell([1500.0, 3000.0, 6000.0], at="start", load=20.0)
    assert ds["frequency"].dims == ("speed", "mode") and ds["frequency"].attrs["units"] == "Hz"
    assert ds["speed"].attrs["units"] == "r/min"
    np.testing.assert_allclose(ds["f_shaft"], [25.0, 50.0, 100.0])
    f = ds["frequency"].where(ds["label"] == "radial contact")
    coll = ds["frequency"].where(ds["label"] == "pocket (collective)").max("mode")
    # the pocket stiffness k_c is linear: its frequency does not move with speed; the outer
    # contacts, loaded by the centrifugal force m r_m w^2 (Eq 6), stiffen with speed (Hertz)
    np.testing.assert_allclose(coll, coll[0], rtol=1e-4)
    assert bool((f.min("mode").diff("speed") > 0).all())
    fig = campbell_figure({"20 N": ds})
    assert isinstance(fig, Figure)
    names = [line.get_label() for line in fig.axes[0].get_lines()]
    assert names == ["1x shaft", "cage (FTF)", "BPFO", "BPFI"]
    with pytest.raises(ParameterError, match="speeds"):
        campbell([0.0])


def test_cli_prints_the_table_and_writes_csv(tmp_path, capsys):
    import pandas as pd

    parser = argparse.ArgumentParser(prog="bearstudy")
    add_cli(parser.add_subparsers(dest="command"))
    path = tmp_path / "modes.csv"
    args = parser.parse_args(["modes", "--speed", "3000", "--set", "slip_speed=cage", "--oscillatory",
                              "--csv", str(path)])
    assert args.run(args) == 0
    out = capsys.readouterr().out
    assert "pocket (collective)" in out and "custom model" in out
    table = pd.read_csv(path)
    assert {"frequency", "growth_rate", "damping_ratio", "label", "eigenvalue_real"} <= set(table.columns)
    assert table.loc[table["label"] == "pocket (collective)", "growth_rate"].iloc[0] > 0
    with pytest.raises(ParameterError, match="k_c"):
        run_cli(parser.parse_args(["modes", "--set", "k_c=-1"]))
