"""The lubricated land of a land-guided cage (docs/model.md, lubricated contacts): Ocvirk's
short journal bearing against the Reynolds pressure integrated numerically, its Couette moment,
a light journal settling at the short bearing's eccentricity and attitude under its weight, and
the lubricated bearing's cage staying inside its clearance on its film."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from bearstudy import interface as I
from bearstudy import laws as L
from bearstudy.params import Params

MU, R, B, C = 0.03, 0.025, 2e-3, 5e-5  # Pa s, m, m, m
K = MU * R * B**3 / C**2


def _reynolds_forces(eps, eps_dot, omega, clip):
    """Force (along e, along its +90 degree turn) on the journal from the short-bearing Reynolds
    equation d/dz(h^3 dp/dz) = 6 mu U dh/dx + 12 mu dh/dt solved in z, integrated numerically over
    theta (from the widest gap, in the sense of rotation), with p < 0 set to 0 (clip) or the
    pi-film (0, pi)."""
    th = np.linspace(0.0, (2.0 if clip else 1.0) * math.pi, 200001)
    h = C * (1.0 + eps * np.cos(th))
    U = R * omega  # effective surface speed (sum of both surfaces')
    # p(theta, z) = 6 mu (U/2 dh/dx + dh/dt) (z^2 - L^2/4) / h^3 ; integrated over z: -mu L^3 (...)/h^3
    dhdx = -C * eps * np.sin(th) / R
    dhdt = C * eps_dot * np.cos(th)
    pz = -MU * B**3 * (0.5 * U * dhdx + dhdt) / h**3  # int p dz
    if clip:
        pz = np.where(pz > 0.0, pz, 0.0)
    # the widest gap theta = 0 lies along -e; theta = pi/2 along -t (theta grows with the rotation)
    f_minus_e = -np.trapezoid(pz * np.cos(th), th) * R
    f_minus_t = -np.trapezoid(pz * np.sin(th), th) * R
    return -f_minus_e, -f_minus_t


@pytest.mark.parametrize("eps", [0.1, 0.5, 0.8, 0.9])
def test_short_bearing_is_ocvirks_against_the_integrated_reynolds_pressure(eps):
    omega = 125.0
    f_n, f_t = L.short_bearing(eps, 0.0, omega, K, C, 0.0)
    ref_n, ref_t = _reynolds_forces(eps, 0.0, omega, clip=True)  # half-Sommerfeld, steady
    assert f_n == pytest.approx(ref_n, rel=1e-5) and f_t == pytest.approx(ref_t, rel=1e-5)
    assert f_n < 0.0 < f_t  # restoring, and turned with the rotation
    # the short bearing's attitude angle and load (Ocvirk's capacity)
    assert math.atan2(f_t, -f_n) == pytest.approx(math.atan(math.pi * math.sqrt(1 - eps**2) / (4 * eps)))
    W = K * omega / 4 * eps * math.sqrt(16 * eps**2 + math.pi**2 * (1 - eps**2)) / (1 - eps**2) ** 2
    assert math.hypot(f_n, f_t) == pytest.approx(W, rel=1e-12)
    # the squeeze terms, pi-film (0, pi), and the mirror image for a reversed film speed
    # (its tangential part times cos(delta), the positive half's shift: 1 where rotation rules)
    f_n, f_t = L.short_bearing(eps, 40.0, omega, K, C, 0.0)
    ref_n, ref_t = _reynolds_forces(eps, 40.0, omega, clip=False)
    steady_t = _reynolds_forces(eps, 0.0, omega, clip=False)[1]
    a = 0.5 * eps * omega
    assert f_n == pytest.approx(ref_n, rel=1e-5)
    assert f_t == pytest.approx(steady_t + a / math.hypot(a, 40.0) * (ref_t - steady_t), rel=1e-5)
    m_n, m_t = L.short_bearing(eps, 40.0, -omega, K, C, 0.0)
    assert (m_n, m_t) == pytest.approx((f_n, -f_t), rel=1e-12)
    # capped squeeze damping: the coefficient on de/dt never above the cap
    cap = 1e-3
    d_n = (L.short_bearing(eps, 1.0, omega, K, C, cap)[0]
           - L.short_bearing(eps, 0.0, omega, K, C, cap)[0]) * C
    assert -d_n <= cap * (1 + 1e-9)


def test_short_bearing_saturates_before_the_land():
    a = L.short_bearing(L.LAND_FILM_EPS_MAX, 0.0, 100.0, K, C, 0.0)
    assert L.short_bearing(1.2, 0.0, 100.0, K, C, 0.0) == a and np.all(np.isfinite(a))


@pytest.mark.parametrize("eps", [0.0, 0.6])
def test_land_couette_is_the_integrated_shear(eps):
    th = np.linspace(0.0, 2.0 * math.pi, 200001)
    h = C * (1.0 + eps * np.cos(th))
    omega = 100.0
    M = np.trapezoid(MU * R * omega / h, th) * R * B * R  # tau R dA
    couette_c = 2 * math.pi * MU * R**3 * B / C
    assert -L.land_couette(eps, omega, couette_c) == pytest.approx(M, rel=1e-8)


def test_a_light_journal_settles_at_the_short_bearings_eccentricity():
    """A cage-like ring (2.3 g) on its film at 125 rad/s under its weight: it settles (the squeeze
    terms damp its orbit) where Ocvirk's load equals its weight, at the attitude angle."""
    m, g, omega = 2.33e-3, 9.81, 125.0
    k = 0.5 * m * g / omega  # a film factor that puts the steady eps near 0.67

    def f(t, s):
        x, y, vx, vy = s
        r = math.hypot(x, y)
        nx, ny = x / r, y / r
        phi_dot = (x * vy - y * vx) / r**2
        f_n, f_t = L.short_bearing(r / C, (vx * nx + vy * ny) / C, omega - 2 * phi_dot, k, C, 0.0)
        return [vx, vy, (f_n * nx - f_t * ny) / m, (f_n * ny + f_t * nx) / m - g]

    sol = solve_ivp(f, (0.0, 0.15), [0.0, -0.5 * C, 0.0, 0.0], rtol=1e-9, atol=1e-14)
    x, y = sol.y[0, -1], sol.y[1, -1]
    eps = math.hypot(x, y) / C
    eps_w = brentq(lambda e: k * omega / 4 * e * math.sqrt(16 * e**2 + math.pi**2 * (1 - e**2))
                   / (1 - e**2) ** 2 - m * g, 1e-6, 0.99)
    assert 0.1 < eps_w < 0.9
    assert eps == pytest.approx(eps_w, rel=1e-3)
    # below the centre, turned with the rotation (counter-clockwise: towards +x) by the attitude angle
    attitude = math.atan(math.pi * math.sqrt(1 - eps_w**2) / (4 * eps_w))
    assert math.atan2(x, -y) == pytest.approx(attitude, rel=1e-3)


def test_the_land_film_is_on_only_for_a_lubricated_land_guided_cage():
    slots = [I.SLOTS[n] for n in ("P_LAND_FILM", "P_LAND_COUETTE", "P_LAND_SQUEEZE_CAP")]
    land = {"cage_guidance": "outer_land", "pocket_clearance": 2e-4, "cage_clearance": 5e-5}
    for kw in ({}, {"lubrication": "ehl"}, land, {**land, "lubrication": "ehl", "cage_guidance": "roller",
                                                    "cage_clearance": 0.0}):
        assert np.all(Params(**kw).to_array()[slots] == 0.0)
    p = Params(lubrication="ehl", **land)
    a = p.to_array()[slots]
    mu = p.oil["eta_mix"]
    assert a[0] == pytest.approx(mu * p.r_o * p.cage_width**3 / p.cage_clearance**2)
    assert a[1] == pytest.approx(2 * math.pi * mu * p.r_o**3 * p.cage_width / p.cage_clearance)
    assert Params(lubrication="ehl", **{**land, "cage_guidance": "inner_land"}).to_array()[slots[0]] == \
        pytest.approx(mu * p.r_i * p.cage_width**3 / p.cage_clearance**2)


def test_a_lubricated_land_guided_cage_runs_on_its_film():
    """The lubricated bearing (200 N) with an outer-land cage: on its film the cage centre's orbit
    stays inside the clearance (mean eccentricity ratio < 1) and the film carries it: the dry
    land's force stays at or near zero most of the time."""
    import bearstudy

    land = {"cage_guidance": "outer_land", "pocket_clearance": 2e-4, "cage_clearance": 5e-5}
    ds = bearstudy.simulate(variant="lubricated", duration=0.02, settle=0.002, sample_rate=20000, **land)
    eps = ds.cage_eccentricity.values / land["cage_clearance"]
    assert np.all(np.isfinite(eps)) and eps.mean() < 1.0
    assert np.mean(ds.cage_land_force.values > 0.0) < 0.5


def _lubricant_off(p, names):
    """The parameter vector with the lubricant's non-traction terms named off (the land film's
    factor left a tiny positive number, so that the kernel keeps its film branch, not Petroff's)."""
    from bearstudy import kernels as Kn

    q = p.copy()
    for name in names:
        q[getattr(Kn, name)] = 1e-300 if name == "P_LAND_FILM" else 0.0
    return q


@pytest.mark.parametrize("guidance", ["outer_land", "inner_land", "fixed"])
def test_the_lubricant_power_is_what_the_kernel_applies(guidance):
    """Power balance of the lubricant's non-traction terms (item 2 of issue 19's round 4): at
    perturbed states of the lubricated bearing, the power that ehl.lubricant_powers counts on the
    states equals the kernel's own, sum_i m_i (a_i - a_i') v_i over every coordinate (a' the
    accelerations with the rolling forces, the drag and the land's film or Petroff moment off).
    In the land-film case the land's dissipation is the film's (Couette moment and film force),
    which the kernel applies instead of the Petroff moment: on the outer land (the ring does not
    turn) it is exactly minus the kernel's land power, and the drag power counts it."""
    from bearstudy import ehl
    from bearstudy import kernels as Kn
    from bearstudy.equilibrium import equilibrium_state

    land = {} if guidance == "fixed" else {"cage_guidance": guidance, "pocket_clearance": 2e-4,
                                            "cage_clearance": 5e-5}
    P = Params.from_dict({"load": 200.0, "speed": 6000.0, **land}, variant="lubricated")
    p = P.to_array()
    y0 = equilibrium_state(P)
    lay = I.layout(P.Z, I.bodies_of(P))
    nq = lay["nq"]
    rng = np.random.default_rng(5)
    ys = np.repeat(y0[None], 12, axis=0)
    ys[:, nq:] *= 1 + rng.normal(0, 0.02, (12, nq))
    ys[:, nq:] += rng.normal(0, 1e-3, (12, nq)) * (np.abs(y0[nq:]).max() > 0)  # ring, cage centre speeds
    if land:
        ring = "i" if guidance == "inner_land" else "o"
        ang = rng.uniform(0, 2 * math.pi, 12)
        e = rng.uniform(0.2, 0.8, 12) * P.cage_clearance
        ys[:, lay["x_c"]] = ys[:, lay[f"x_{ring}"]] + e * np.cos(ang)
        ys[:, lay["y_c"]] = ys[:, lay[f"y_{ring}"]] + e * np.sin(ang)
    times = rng.uniform(0, 0.01, 12)
    accel = np.empty_like(ys)
    forces = np.empty((12, Kn.N_ROLLER_FORCES, P.Z))
    Kn.observe(times, ys, p, accel, forces)
    m = np.array(I.inertias(P))

    def kernel_power(q):
        a_off = np.array([Kn.rhs_numpy_call(t, y, q) for t, y in zip(times, ys, strict=True)])
        return ((accel[:, nq:] - a_off[:, nq:]) * m * ys[:, nq:]).sum(axis=1)

    every = ["P_RR_I", "P_RR_O", "P_DRAG", "P_CAGE_DRAG"]
    every += ["P_LAND_COUETTE", "P_LAND_FILM"] if land else []
    expected = kernel_power(_lubricant_off(p, every))
    got = ehl.lubricant_powers(P, ys, forces, times)
    scale = np.abs(got["rolling"]).max()
    np.testing.assert_allclose(got["states"], expected, rtol=1e-7, atol=1e-9 * scale)
    assert np.all(got["rolling"] > 0) and np.all(got["drag"] > 0)
    if land:
        land_kernel = kernel_power(_lubricant_off(p, ["P_LAND_COUETTE", "P_LAND_FILM"]))
        assert np.all(np.abs(land_kernel) > 0)  # the film acts
        if guidance == "outer_land":
            np.testing.assert_allclose(got["land"], -land_kernel, rtol=1e-7, atol=1e-12 * scale)
        # the Petroff moment is not what the kernel applies here: it would count something else
        petroff = p[Kn.P_CAGE_DRAG] * ys[:, nq + lay["phi_c"]] ** 2
        assert not np.allclose(got["land"], petroff, rtol=1e-3)
    else:
        np.testing.assert_allclose(got["land"], p[Kn.P_CAGE_DRAG] * ys[:, nq + lay["phi_c"]] ** 2, rtol=1e-12)
        assert "land_film" not in I.bodies_of(P)


def test_the_land_film_force_and_moment_are_dataset_variables_shown_by_show(tmp_path, capsys):
    """A short lubricated outer-land run stores the land film's force and Couette moment with
    units and long names (none without the film), their summaries and the land's power, and
    `bearstudy show` prints them."""
    import bearstudy
    from bearstudy.cli import main
    from bearstudy.io import write_result

    land = {"cage_guidance": "outer_land", "pocket_clearance": 2e-4, "cage_clearance": 5e-5}
    ds = bearstudy.simulate(variant="lubricated", duration=0.004, settle=0.0, sample_rate=20000, **land)
    for name, units in (("cage_land_film_force", "N"), ("cage_land_film_moment", "N m")):
        assert ds[name].attrs["units"] == units and ds[name].attrs["long_name"]
        assert ds[name].dims == ("time",)
    assert "cage_land_film_fx" not in ds
    assert float(ds.cage_land_film_force.max()) > 0
    assert float(ds.cage_land_film_force_max) == float(ds.cage_land_film_force.max())
    assert ds.cage_land_power.attrs["units"] == "W" and float(ds.cage_land_power) > 0
    # the Couette moment drags the cage against its rotation on the standing outer ring
    assert np.all(ds.cage_land_film_moment.values < 0)
    dry = bearstudy.simulate(variant="engineering", duration=0.002, settle=0.0, sample_rate=20000, **land)
    assert "cage_land_film_force" not in dry and "cage_land_force" in dry
    store = tmp_path / "run.zarr"
    write_result(ds, store)
    assert main(["show", str(store)]) == 0
    assert "land film" in capsys.readouterr().out
