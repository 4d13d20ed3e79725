"""The lubricated variant (docs/model.md, lubricated contacts): the lubricant and every EHL law
against its published form or an independent published formula, bad oil values, the kernel
against the NumPy reference, and the energy balance with the new dissipative terms counted."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference import Reference
from scipy.integrate import solve_ivp

from bearstudy import Params, SolverSettings
from bearstudy import kernels as K
from bearstudy import laws as L
from bearstudy import lubricant as lub
from bearstudy.equilibrium import equilibrium_state
from bearstudy.params import ParameterError

Z = 13
NQ = 3 * Z + 5
E = lub.E_REDUCED


# ------------------------------------------------------------------ the lubricant
def test_walther_law_passes_through_both_points_and_thins_monotonically():
    for g in lub.VG_GRADES:
        nu100 = lub.NU100_VI95[g]
        assert lub.kinematic_viscosity(g, nu100, 40.0) == pytest.approx(g, rel=1e-12)
        assert lub.kinematic_viscosity(g, nu100, 100.0) == pytest.approx(nu100, rel=1e-12)
        nus = [lub.kinematic_viscosity(g, nu100, T) for T in range(0, 151, 10)]
        assert np.all(np.diff(nus) < 0)
    # beta = -d ln nu / dT against a central difference
    T, h = 60.0, 1e-4
    nu = lambda t: lub.kinematic_viscosity(68, 8.7, t)  # noqa: E731
    beta_fd = -(math.log(nu(T + h)) - math.log(nu(T - h))) / (2 * h)
    assert lub.viscosity_temperature_coefficient(68, 8.7, T) == pytest.approx(beta_fd, rel=1e-6)


def test_gold_pressure_viscosity_and_parker_fraction_follow_their_forms():
    # Gold et al. 2001, mineral oil: alpha = 9.904 nu^0.139 1/GPa; VG 68 at 40 degC: 17.8 1/GPa,
    # inside the 15-25 1/GPa of mineral oils at 40 degC (Harris & Kotzalas vol 1)
    assert lub.pressure_viscosity_gold(68.0) == pytest.approx(9.904 * 68**0.139 * 1e-9, rel=1e-12)
    assert 1.5e-8 < lub.pressure_viscosity_gold(68.0) < 2.5e-8
    # Parker: X = 1e5 Q^0.37 / (n d_m^1.7) %, Q [cm3/min], d_m [mm]
    X = lub.oil_air_fraction(100 / 6e7, 3000.0, 0.0382)
    assert X == pytest.approx(1e5 * 100**0.37 / (3000 * 38.2**1.7) / 100, rel=1e-12)
    assert lub.oil_air_fraction(100 / 6e7, 6000.0, 0.0382) == pytest.approx(X / 2, rel=1e-12)


ALLOWED = "is invalid: allowed is a finite number"


@pytest.mark.parametrize("values, match", [
    ({"oil_grade": "VG69"}, "oil_grade = 'VG69' is invalid: allowed is one of 'VG32'"),
    ({"oil_grade": "custom", "oil_nu40": -5.0}, f"oil_nu40 = -5.0 {ALLOWED} >= 1"),
    ({"pressure_viscosity": -1e-8}, f"pressure_viscosity = -1e-08 {ALLOWED} >= 0"),
    ({"oil_temperature": 180.0}, f"oil_temperature = 180.0 {ALLOWED} >= 0 and <= 150"),
    ({"oil_grade": "custom", "oil_nu40": 10.0, "oil_nu100": 2.6, "oil_temperature": 150.0},
     "oil_temperature = 150 degC is invalid: the oil's viscosity there would be"),
    ({"oil_grade": "custom", "oil_nu40": 50.0, "oil_nu100": 60.0}, "oil_nu100 = 60 mm2/s is invalid"),
])
def test_bad_oil_values_get_a_named_error(values, match):
    with pytest.raises(ParameterError, match=match.replace("(", r"\(").replace("+", r"\+")):
        Params.from_dict(values, variant="lubricated")


def test_lubricated_variant_is_named_and_leaves_the_others_dry():
    P = Params.from_dict({}, variant="lubricated")
    assert P.variant == "lubricated" and P.lubrication == "ehl" and P.oil_grade == "VG68"
    assert P.oil_temperature == 60.0 and P.clearance == Params.from_dict({}, variant="engineering").clearance
    for name in ("paper", "consistent", "engineering"):
        Q = Params.from_dict({}, variant=name)
        assert Q.variant == name and Q.lubrication == "dry"
        assert np.all(Q.to_array()[K.P_LUB:] == 0.0)  # the new slots are off


# ------------------------------------------------------------------ the EHL laws
POINTS = [(2.8, 5e3, 2.8e-3, 0.024, 1.6e-8), (10.0, 2e5, 2.8e-3, 0.05, 2e-8),
          (1.0, 5e5, 3.9e-3, 0.01, 1.3e-8)]


@pytest.mark.parametrize("u, w, R, eta0, alpha", POINTS)
def test_pan_hamrock_film_is_its_formula_and_near_dowson_higginson(u, w, R, eta0, alpha):
    """Pan & Hamrock (1989): H_c = 2.922 W'^-0.166 U^0.692 G^0.470, H_min = 1.714 W'^-0.128
    U^0.694 G^0.568.  Dowson & Higginson's minimum film (1977 form, H_min = 2.65 U^0.7 G^0.54
    W'^-0.13), an independent fit, agrees within 30 %; the central film exceeds the minimum."""
    W, U, G = w / (E * R), eta0 * u / (E * R), alpha * E
    h_c = L.film_line(u, w, R, E, eta0, alpha, *L.PH_CENTRAL)
    h_m = L.film_line(u, w, R, E, eta0, alpha, *L.PH_MINIMUM)
    assert h_c == pytest.approx(R * 2.922 * W**-0.166 * U**0.692 * G**0.470, rel=1e-12)
    assert h_m == pytest.approx(R * 1.714 * W**-0.128 * U**0.694 * G**0.568, rel=1e-12)
    dh = R * 2.65 * U**0.7 * G**0.54 * W**-0.13
    assert 0.7 < h_m / dh < 1.3
    assert h_c > h_m
    assert L.film_line(0.0, w, R, E, eta0, alpha, *L.PH_CENTRAL) == 0.0


def test_thermal_factor_is_gupta_and_near_murch_wilson():
    """Gupta et al. (1992) at p_h/E' -> 0 and pure rolling is 1/(1 + 0.213 L^0.64); Murch &
    Wilson's (1975) independent fit 3.94/(3.94 + L^0.62) agrees within 10 % for L = 0.1-10;
    sliding (SRR) reduces the film further."""
    assert L.thermal_factor(0.0, 0.01, 0.0) == 1.0
    for Lt in (0.1, 0.5, 1.0, 3.0, 10.0):
        g = L.thermal_factor(Lt, 0.0, 0.0)
        assert g == pytest.approx(1 / (1 + 0.213 * Lt**0.64), rel=1e-12)
        assert g == pytest.approx(3.94 / (3.94 + Lt**0.62), rel=0.1)
        assert L.thermal_factor(Lt, 0.005, 0.5) < L.thermal_factor(Lt, 0.005, 0.0) < g


def test_the_hot_path_forms_are_the_laws_to_rounding():
    """The kernel's cheaper forms (docs/reproduction.md, lubricated cost): tanh from one expm1 and
    the thermal factor's two powers from one logarithm give the library's values to rounding,
    tanh odd and exact near zero (where 1 - exp would cancel)."""
    z = np.r_[0.0, np.geomspace(1e-300, 1e-8, 7), np.geomspace(1e-8, 40.0, 300), 800.0]
    for x in np.r_[z, -z]:
        assert L.tanh(x) == pytest.approx(math.tanh(x), rel=4e-16, abs=0.0)
        assert L.tanh(-x) == -L.tanh(x)
    for Lt in np.geomspace(1e-4, 30.0, 40):
        for ph, srr in ((0.0, 0.0), (0.004, 0.0), (0.004, 0.3)):
            srr_term = 1.0 + 2.23 * srr**0.83 if srr > 0 else 1.0
            direct = (1 - 13.2 * ph * Lt**0.42) / (1 + 0.213 * srr_term * Lt**0.64)
            got = L.thermal_factor_ln(math.log(Lt), ph, srr_term)
            assert got == pytest.approx(min(max(direct, 0.05), 1.0), rel=1e-14)


def traction_args(P_params, side=0, **over):
    c = P_params._lubricated_constants()
    oil = P_params.oil
    k = "io"[side]
    args = dict(half_c=c[f"half_{k}"], l=P_params.l, film_c=c[f"film_{k}"], E=E, eta0=oil["eta0"],
                alpha=oil["alpha"], therm_c=c["therm"], lam=P_params.traction_limit,
                shear_modulus=P_params.oil_shear_modulus, cap_c=c["cap"], fsign=1.0)
    args.update(over)
    return args


def test_ehl_traction_is_odd_smooth_limited_and_its_zero_slip_slope_is_capped():
    P = Params.from_dict({}, variant="lubricated")
    args = traction_args(P)
    F = lambda dv, Pc=200.0, u=3.0, **o: L.ehl_traction(dv, Pc, u, **{**args, **o})  # noqa: E731
    for dv in (1e-4, 0.01, 0.3, 3.0):
        assert F(-dv) == -F(dv) and F(dv) > 0
    assert F(0.0) == 0.0 and F(0.1, Pc=0.0) == 0.0
    assert F(100.0) == pytest.approx(P.traction_limit * 200.0, rel=1e-6)  # the limiting shear stress
    # smooth through zero: the slope from either side agrees, and equals the series compliance's
    eps = 1e-9
    slope = (F(eps) - F(-eps)) / (2 * eps)
    assert (F(2 * eps) - F(eps)) / eps == pytest.approx(slope, rel=1e-5)
    # the zero-slip slope keeps the spin relaxation time m / (2 S P) above tau_min, for any load
    for Pc in (1.0, 100.0, 3000.0):
        for u in (0.1, 1.0, 10.0):
            S = (F(eps, Pc=Pc, u=u) - F(-eps, Pc=Pc, u=u)) / (2 * eps) / Pc
            assert P.m / (2 * S * Pc) >= P.traction_relaxation * (1 - 1e-6)
    # without the numerical compliance, the physical slope at a heavy, slow contact is stiffer
    S_free = L.ehl_traction(eps, 3000.0, 0.1, **{**args, "cap_c": 0.0}) / eps / 3000.0
    assert P.m / (2 * S_free * 3000.0) < P.traction_relaxation
    # the Bair & Winer form lam (1 - exp(-S dv / lam)) has the same slope and limit: tanh lies
    # within 25 % of it everywhere
    for dv in np.geomspace(1e-5, 10, 30):
        S = slope / 200.0
        bw = P.traction_limit * (1 - math.exp(-S * dv / P.traction_limit)) * 200.0
        assert F(dv) == pytest.approx(bw, rel=0.25)


def test_rolling_force_and_drag_follow_their_forms():
    """F_R = 2.86 E' R l G^0.022 U^0.66 W^0.47 from the dimensionless groups; F_D = C_D rho D l v|v|/2;
    Petroff's land moment 2 pi eta r^3 b omega / c."""
    P = Params.from_dict({}, variant="lubricated")
    c, oil = P._lubricated_constants(), P.oil
    for side, R in enumerate(P.contact_radii):
        for u, Pc in ((2.8, 30.0), (12.0, 2000.0)):
            U, W, G = oil["eta0"] * u / (E * R), Pc / (E * R * P.l), oil["alpha"] * E
            expected = 2.86 * E * R * P.l * G**0.022 * U**0.66 * W**0.47
            assert L.rolling_resistance(u, Pc, c[f"rr_{'io'[side]}"]) == pytest.approx(expected, rel=1e-12)
    assert L.rolling_resistance(0.0, 30.0, 1.0) == 0.0 == L.rolling_resistance(1.0, 0.0, 1.0)
    v = 2.7
    F_D = 0.5 * c["C_D"] * oil["rho_mix"] * 2 * P.r_r * P.l * v**2
    assert L.roller_drag(v, c["drag"]) == pytest.approx(F_D, rel=1e-12) == -L.roller_drag(-v, c["drag"])
    M = 2 * math.pi * oil["eta_mix"] * P.r_o**3 * P.cage_width / P.cage_land_clearance * 130.0
    assert L.cage_drag(130.0, c["cage"]) == pytest.approx(M, rel=1e-12)


# ------------------------------------------------------------------ the assembled model
def test_lubricated_kernel_matches_numpy_reference():
    rng = np.random.default_rng(3)
    for values in ({}, {"oil_temperature": 100.0, "load": 2000.0, "speed": 8000.0}):
        params = Params.from_dict({"load": 200.0, **values}, variant="lubricated")
        ref, p = Reference(params), params.to_array()
        y0 = equilibrium_state(params)
        for _ in range(10):
            y = y0.copy()
            y[:NQ] += rng.normal(0, 1, NQ) * np.r_[np.full(Z, 1.0), np.full(Z, 1e-7), np.full(Z, 3e-8),
                                                   np.full(2, 3e-8), [1e-7], np.full(2, 3e-8)]
            y[NQ:] *= 1 + rng.normal(0, 0.01, NQ)
            t = rng.uniform(0, 0.5)
            expected = ref.rhs(t, y)
            got = K.rhs_numpy_call(t, y, p)
            np.testing.assert_allclose(got, expected, rtol=1e-8, atol=1e-9 * np.abs(expected).max())


def test_energy_balance_with_lubricated_contacts_counts_the_new_dissipation():
    """E(t) - E(0) = work of the non-potential terms, now with the EHL tractions, the rolling
    forces on the orbit and the rings, the roller drag and the cage's land; the lubricant's own
    terms dissipate, far beyond the balance's error."""
    P = Params.from_dict({"load": 50.0, "speed": 6000.0}, variant="lubricated")
    y0 = equilibrium_state(P)
    y0[3 * Z + 1] -= 5e-8
    y0[NQ:NQ + Z] *= 0.99
    ref = Reference(P)

    def f(t, z):
        y = z[:-2]
        return np.r_[ref.rhs(t, y), ref.nonpotential_power(t, y), ref.lubricant_power(t, y)]

    atol = SolverSettings().tighter(1e4).tolerances(Z)[0]
    sol = solve_ivp(f, (0, 1e-4), np.r_[y0, 0.0, 0.0], method="DOP853", rtol=1e-11,
                    atol=np.r_[atol, 1e-16, 1e-16])
    z = sol.y[:, -1]
    E0, E1, W, W_lub = ref.energy(0.0, y0), ref.energy(1e-4, z[:-2]), z[-2], z[-1]
    residual = abs(E1 - E0 - W)
    assert abs(E1 - E0) > 1e-8
    assert residual < 1e-4 * abs(E1 - E0)
    assert W_lub < -1000 * residual


def test_lubricated_run_stores_film_lambda_and_zone_slips_and_show_prints_them(tmp_path, capsys):
    """A short run at the validation point (3000 r/min, 20 N): the film variables exist with
    units, the film is a fraction of a micrometre (Pan & Hamrock at these loads and speeds), the
    rollers outside the load zone lag more than those in it, and `bearstudy show` prints it."""
    from bearstudy import simulate
    from bearstudy.cli import main

    ds = simulate(variant="lubricated", speed=3000.0, load=20.0, duration=0.02, settle=0.01)
    for name in ("film_central_i", "film_min_o", "lambda_i", "film_min_loaded", "lambda_loaded",
                 "roller_slip_in_zone", "roller_slip_out_zone", "traction_power", "drag_power"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    h = float(ds.film_min_loaded)
    assert 0.05e-6 < h < 1e-6
    assert float(ds.film_central_i.max()) > float(ds.film_min_i.max())
    assert float(ds.drag_power) > 0 and float(ds.traction_power) > 0
    assert float(ds.roller_slip_out_zone) > float(ds.roller_slip_in_zone)
    from bearstudy.io import write_result

    store = tmp_path / "run.zarr"
    write_result(ds, store)
    assert main(["show", str(store)]) == 0
    out = capsys.readouterr().out
    assert "minimum film" in out and "outside it" in out


# ------------------------------------------------------------------ the skidding study
def test_skidding_plan_runs_the_lubricated_bearing_over_load_speed_and_oil_temperature():
    from bearstudy.plans import plan

    paper = {"validation": {"base": {"speed": 3000, "load": 20, "gravity": 1}},
             "gravity": {"grid": {"gravity": [1.0]}},
             "load_speed": {"grid": {"load": [20], "speed": [3000]}},
             "mass_out": {"grid": {"m_out": [5]}}, "mass_in": {"grid": {"m_in": [5]}}}
    cfg = {"variants": ["consistent"], "solver": {"duration": 0.01, "settle": 0.002},
           "studies": {**paper, "skidding": {"grid": {"load": [10, 1000], "speed": [1000, 10000],
                                                       "oil_temperature": [40, 100]}}}}
    st = plan(cfg)["skidding"]
    assert st.dims == ("variant", "load", "speed", "oil_temperature") and len(st.cases) == 8
    case = st.cases["lubricated_load10_speed10000_oil_temperature40"]
    P = Params.from_dict(case.params)
    assert P.variant == "lubricated" and P.oil_temperature == 40.0 and P.speed == 10000.0
    bad = {**cfg, "studies": {**cfg["studies"], "skidding": {"grid": {"load": [10], "speed": [3000],
                                                                      "oil_temperature": [200]}}}}
    with pytest.raises(Exception, match="oil_temperature"):
        plan(bad)


def synthetic_skidding(sign_speed: int, sign_load: int, sign_T: int):
    import xarray as xr

    load, speed, T = np.array([10.0, 100, 1000]), np.array([1000.0, 3000, 10000]), np.array([40.0, 70, 100])
    base = (np.log(speed)[None, :, None] * sign_speed + np.log(load)[:, None, None] * sign_load
            + T[None, None, :] / 30 * sign_T)
    dims = ("variant", "load", "speed", "oil_temperature")
    coords = {"variant": ["lubricated"], "load": load, "speed": speed, "oil_temperature": T}
    data = {name: (dims, (base + k)[None]) for k, name in enumerate(
        ("cage_slip_rate", "roller_slip_in_zone", "roller_slip_out_zone"))}
    for name in ("film_min_loaded", "lambda_loaded", "traction_power", "drag_power"):
        data[name] = (dims, np.ones((1, 3, 3, 3)))
    return xr.Dataset(data, coords=coords)


def test_skidding_rules_and_report_follow_the_published_signs():
    """The report's rule on synthetic aggregates: slip built to rise with speed and fall with load
    and temperature holds every published trend; the opposite signs hold none; the headline rhos
    are +1 / -1 for a monotone grid."""
    from bearstudy import skidding as S
    from bearstudy.report_engineering import skidding_section

    good = S.summary(synthetic_skidding(+1, -1, -1))
    assert (good["verdict"] == "holds").all()
    bad = S.summary(synthetic_skidding(-1, +1, +1))
    assert (bad["verdict"] == "does not hold").all()
    h = S.headline(synthetic_skidding(+1, -1, -1))
    assert h["rho_speed"] == pytest.approx(1.0) and h["rho_load"] == pytest.approx(-1.0)
    text = "\n".join(skidding_section(synthetic_skidding(+1, -1, -1), 9))
    assert "rho = 1" in text and "speed holds, load holds, oil temperature holds" in text
    assert "validity" not in text
    # a run outside the validity envelope is named by the section
    ds = synthetic_skidding(+1, -1, -1)
    valid = np.ones((1, 3, 3, 3))
    valid[0, 2, 1, 0] = 0.0
    ds["run_valid"] = (("variant", "load", "speed", "oil_temperature"), valid)
    assert S.invalid_cases(ds) == [{"load": 1000.0, "speed": 3000.0, "oil_temperature": 40.0}]
    assert "1 of 27 runs fail a bound of the validity envelope" in "\n".join(skidding_section(ds, 9))
    import xarray as xr

    # a grid too small for any trend (the tiny workflow's) still gets its section
    small = ds.isel(speed=[1], oil_temperature=[0, 2], load=[0, 2])
    assert S.line_rhos(small, "cage_slip_rate", "oil_temperature", "load") == {}
    assert "undetermined" in "\n".join(skidding_section(small, 9))
    run = xr.Dataset({"film_min_loaded": ((), 1e-7)}, attrs={"validity": "invalid"})
    assert float(S.skidding_run(run)["run_valid"]) == 0.0
    run.attrs["validity"] = "warning"
    assert float(S.skidding_run(run)["run_valid"]) == 1.0
