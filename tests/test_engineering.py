"""The engineering bearing (clearance, contact and pocket damping, unbalance, ring weight) against
theory nobody here wrote: Harris' load zone with clearance, the damped oscillator's decay, the
energy balance with damping counted, and the kernel against the NumPy reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference import Reference
from scipy.integrate import quad, solve_ivp

from bearstudy import Params, SolverSettings, theory
from bearstudy import kernels as K
from bearstudy import laws as L
from bearstudy.equilibrium import _solve_displacements as solve_displacements
from bearstudy.equilibrium import equilibrium_state
from bearstudy.params import CLEARANCE_GROUPS, ParameterError
from bearstudy.simulate import integrate

Z = 13
NQ = 3 * Z + 5
N = 10 / 9  # line contact


def forces_at(params, y, t=0.0):
    forces = np.empty((1, K.N_ROLLER_FORCES, params.Z))
    K.observe(np.array([t]), y[None, :].copy(), params.to_array(), np.empty((1, y.size)), forces)
    return forces[0]


# ------------------------------------------------------------------ clearance: Harris' load zone
@pytest.mark.parametrize("group, F_r", [("CN", 500.0), ("C4", 2000.0), ("C2", 200.0)])
def test_load_zone_with_clearance_matches_harris(group, F_r):
    """Harris & Kotzalas, Rolling Bearing Analysis (5th ed.), Sect 7.2: with diametral clearance
    P_d and rigid rings displaced by delta_r, roller psi carries
    Q(psi) = Q_max [1 - (1 - cos psi) / (2 eps)]^n inside the load zone |psi| < psi_l, with
    eps = (1 - P_d / (2 delta_r)) / 2, cos psi_l = P_d / (2 delta_r), and F_r = Z Q_max J_r(eps),
    J_r = (1/Z) sum_j [...]^n cos psi_j for Z discrete rollers."""
    P = Params(load=F_r, gravity=0.0, clearance=group)
    assert P.clearance == pytest.approx(CLEARANCE_GROUPS[group])
    # Harris' J_r assumes a symmetric roller set about the load line: put roller 11 at the bottom
    offset = -np.pi / 2 - 2 * np.pi * 10 / Z
    y = np.zeros(2 * NQ)
    y[Z:2 * Z] = offset
    y[3 * Z + 2] = offset
    y = solve_displacements(P.replace(speed=0.0, load_mode="constant"), y)
    Pi = forces_at(P, y)[0]
    psi = 2 * np.pi * np.arange(Z) / Z + offset + np.pi / 2  # angle from the load line (-y)
    # Harris: F_r = Z Q_max J_r with Q_max = K_n (delta_r - P_d/2)^n, solved in bearstudy.theory
    zone = theory.harris_load_zone(F_r, P.clearance, Z, theory.contact_constant(P.k_i, P.k_o), N, psi)
    delta_r, eps = zone.delta_r, zone.eps
    Q = zone.load(psi)
    np.testing.assert_allclose(Pi, Q, rtol=1e-3, atol=1e-3 * Q.max())
    psi_l = math.acos(P.clearance / (2 * delta_r))
    assert zone.psi_l == pytest.approx(psi_l)
    wrapped = np.abs((psi + np.pi) % (2 * np.pi) - np.pi)
    assert np.all(Pi[wrapped < psi_l - 1e-9] > 0) and np.all(Pi[wrapped > psi_l + 1e-9] < 1e-9 * F_r)
    assert 0 < eps < 0.5  # a partial load zone: less than half the rollers loaded
    # the ring's displacement against the pedestal is delta_r along the load
    rel_y = y[3 * Z + 1] - y[3 * Z + 4]
    assert -rel_y == pytest.approx(delta_r, rel=1e-4)
    assert abs(y[3 * Z] - y[3 * Z + 3]) < 1e-2 * delta_r  # symmetric: at most a neutral sideways drift


def test_harris_continuous_load_integral_for_reference():
    """The load-zone integral as used above reproduces Harris' tabulated J_r(0.5) = 0.2453 for
    line contact (Harris & Kotzalas, Table 7.1, computed with n = 1.1; the paper's 10/9 gives
    0.2448), a check that the formula used is Harris'."""
    def J(eps, n):
        psi_l = math.acos(1 - 2 * eps)
        return quad(lambda s: (1 - (1 - math.cos(s)) / (2 * eps)) ** n * math.cos(s), -psi_l,
                    psi_l)[0] / (2 * math.pi)

    assert J(0.5, 1.1) == pytest.approx(0.2453, abs=1e-4)  # Harris tabulates n = 1.1


def test_clearance_unloads_rollers_outside_the_load_zone_and_they_slip_more():
    """Engineering variant, 3000 r/min, 100 N: the rollers above the shaft carry no load on the
    inner race and lag the pure-rolling spin more than the loaded ones (skidding out of the zone)."""
    P = Params.from_dict({"load": 100.0}, variant="engineering")
    times, states, _ = integrate(P, SolverSettings(duration=0.06, settle=0.04, sample_rate=50000))
    forces = np.empty((times.size, K.N_ROLLER_FORCES, Z))
    K.observe(times, states, P.to_array(), np.empty_like(states), forces)
    beta = 2 * np.pi * np.arange(Z) / Z + states[:, Z:2 * Z]  # Eq 5, integrated
    psi = np.abs((beta + np.pi / 2 + np.pi) % (2 * np.pi) - np.pi)  # 0 at the bottom (the load)
    Pi = forces[:, 0, :]
    slip = (P.spin_pure - states[:, NQ:NQ + Z]) / P.spin_pure
    # Harris' load zone, sample by sample: with rigid rings roller j is loaded where the rings'
    # relative displacement closes the clearance, (u_i - u_o) . e_r > P_d / 2
    u = states[:, [3 * Z, 3 * Z + 1]] - states[:, [3 * Z + 3, 3 * Z + 4]]
    approach = u[:, :1] * np.cos(beta) + u[:, 1:] * np.sin(beta) - P.clearance / 2
    outside, inside = approach < -5e-8, approach > 5e-8  # 50 nm either side of touching
    assert outside.mean() > 0.4 and inside.mean() > 0.05  # a partial load zone
    assert np.all(Pi[outside] == 0.0)  # out of the load zone: unloaded
    assert np.all(Pi[inside] > 0.0)
    assert slip[outside].mean() > 2 * slip[inside].mean()
    assert np.all(psi[inside] < np.pi / 2)  # the zone is under the load


# ------------------------------------------------------------------ damping law
@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.3])
def test_single_damped_contact_decays_as_the_linear_oscillator(zeta):
    """A roller mass on one preloaded damped Hertz contact, integrated by scipy (a solver we did
    not write): small oscillations decay with log decrement 2 pi zeta / sqrt(1 - zeta^2)."""
    k, m, F0 = 6.02e9, 1.83e-3, 50.0
    x_eq = (F0 / k) ** (1 / N)

    def f(t, z):
        return [z[1], (F0 - L.damped_hertz(k, z[0], z[1], zeta, m)) / m]

    k_t = N * k * x_eq ** (N - 1)
    omega_n = math.sqrt(k_t / m)
    period = 2 * math.pi / (omega_n * math.sqrt(1 - zeta**2))
    sol = solve_ivp(f, (0, 6 * period), [x_eq * 1.001, 0.0], method="DOP853", rtol=1e-11,
                    atol=1e-20, dense_output=True)
    t = np.linspace(0, 6 * period, 60001)
    x = sol.sol(t)[0] - x_eq
    peaks = [i for i in range(1, len(t) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 0]
    ratios = x[peaks[:-1]] / x[peaks[1:]]
    measured = np.log(ratios).mean()
    assert measured == pytest.approx(2 * math.pi * zeta / math.sqrt(1 - zeta**2), rel=0.01)


def test_damped_contact_never_pulls_and_equals_hertz_without_damping():
    rng = np.random.default_rng(0)
    for _ in range(200):
        gap, rate = rng.normal(0, 1e-6), rng.normal(0, 1.0)
        P = L.damped_hertz(6e9, gap, rate, 0.3, 1.8e-3)
        assert P >= 0.0
        if gap <= 0:
            assert P == 0.0
        assert L.damped_hertz(6e9, gap, rate, 0.0, 1.8e-3) == L.hertz(6e9, gap)
    # an opening contact with a fast rate: the viscous term would pull, the law clamps it to 0
    assert L.damped_hertz(6e9, 1e-7, -100.0, 0.3, 1.8e-3) == 0.0
    fc, rc = L.pocket(1e8, 0.0191, 1e-6, -1e3, 0.3, 1e-3)
    assert fc == 0.0 and rc == 0.0  # the pocket too
    fc, rc = L.pocket(1e8, 0.0191, -1e-6, 0.0, 0.3, 1e-3)
    assert fc == 0.0 and rc == pytest.approx(1e8 * 0.0191 * 1e-6)


def test_engineering_kernel_matches_numpy_reference():
    rng = np.random.default_rng(2)
    for values in ({}, {"load_mode": "unbalance", "unbalance": 1e-4, "load": 30.0},
                   {"clearance": "C4", "contact_damping": 0.5, "pocket_damping": 1.0}):
        params = Params.from_dict({"load": 200.0, **values}, variant="engineering")
        ref, p = Reference(params), params.to_array()
        y0 = equilibrium_state(params)
        for _ in range(20):
            y = y0.copy()
            y[:NQ] += rng.normal(0, 1, NQ) * np.r_[np.full(Z, 1.0), np.full(Z, 1e-7), np.full(Z, 3e-8),
                                                   np.full(2, 3e-8), [1e-7], np.full(2, 3e-8)]
            y[NQ:] *= 1 + rng.normal(0, 0.01, NQ)
            y[NQ:] += rng.normal(0, 1e-3, NQ)
            t = rng.uniform(0, 0.5)
            expected = ref.rhs(t, y)
            got = K.rhs_numpy_call(t, y, p)
            np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_energy_balance_with_damping_counts_the_damping_work():
    """E(t) - E(0) = work of the non-potential terms (friction, pedestal, load, and now contact
    and pocket damping), to integrator accuracy; the damping work is dissipative and a real part
    of the balance (1000x the residual)."""
    P = Params.from_dict({"load": 50.0, "ring_gravity": False, "contact_damping": 0.2,
                          "pocket_damping": 0.2}, variant="engineering")
    y0 = equilibrium_state(P)
    y0[3 * Z + 1] -= 5e-8  # start off equilibrium so that the contacts ring and are damped
    y0[Z:2 * Z] += 2e-7
    ref = Reference(P)

    def f(t, z):
        y = z[:-2]
        return np.r_[ref.rhs(t, y), ref.nonpotential_power(t, y), ref.damping_power(t, y)]

    atol = SolverSettings().tighter(1e4).tolerances(Z)[0]
    sol = solve_ivp(f, (0, 1e-4), np.r_[y0, 0.0, 0.0], method="DOP853", rtol=1e-11,
                    atol=np.r_[atol, 1e-16, 1e-16])
    z = sol.y[:, -1]
    E0, E1, W, W_damp = ref.energy(0.0, y0), ref.energy(1e-4, z[:-2]), z[-2], z[-1]
    residual = abs(E1 - E0 - W)
    assert abs(E1 - E0) > 1e-8
    assert residual < 1e-4 * abs(E1 - E0)
    assert W_damp < -1000 * residual  # damping removes energy, far beyond the balance's error


def test_unbalance_force_rotates_with_the_shaft():
    """load_mode 'unbalance': the shaft feels m_u e omega^2 (cos wt, sin wt) besides the constant
    F_a; with no rollers touching this is the whole force on it."""
    P = Params(load_mode="unbalance", unbalance=2e-4, load=10.0, speed=3000.0)
    y = np.zeros(2 * NQ)
    y[3 * Z + 1] = 0.0
    omega = P.omega_shaft
    for t in (0.0, 0.001, 0.0037):
        dydt = K.rhs_numpy_call(t, y, P.to_array())
        f = np.array(dydt[NQ + 3 * Z:NQ + 3 * Z + 2]) * P.m_in
        expected = 2e-4 * omega**2 * np.array([math.cos(omega * t), math.sin(omega * t)]) - [0, 10.0]
        np.testing.assert_allclose(f, expected, rtol=1e-12)


# ------------------------------------------------------------------ start and settling
def test_zero_start_with_damping_settles():
    """Engineering variant, 100 N: from a zero start the pedestal's vibration (RMS of ay_o over
    10 ms windows) is 5x the equilibrium start's at first and within a factor 1.6 of it after
    40 ms.  The contact modes decay in microseconds with the damping; what takes the 40 ms is
    the rings' settling on the pedestal damping (2 m_out / c = 7.7 ms): docs/model.md."""
    P = Params.from_dict({"load": 100.0}, variant="engineering")
    rms = {}
    for initial in ("zero", "equilibrium"):
        s = SolverSettings(duration=0.05, settle=0.0, sample_rate=50000, initial=initial)
        times, states, _ = integrate(P, s)
        acc = np.empty_like(states)
        K.observe(times, states, P.to_array(), acc, np.empty((times.size, K.N_ROLLER_FORCES, Z)))
        a = acc[:, NQ + 3 * Z + 4]
        rms[initial] = [np.sqrt(np.mean(a[(times >= w) & (times < w + 0.01)] ** 2)) for w in (0.0, 0.04)]
    assert rms["zero"][0] > 5 * rms["equilibrium"][0]
    assert rms["zero"][1] < 1.6 * rms["equilibrium"][1]


# ------------------------------------------------------------------ input
@pytest.mark.parametrize("values, match", [
    ({"clearance": -1e-6}, "clearance = -1e-06 is invalid"),
    ({"clearance": "C7"}, "clearance = 'C7' is invalid: allowed is .* or one of 'C2', 'CN'"),
    ({"clearance": 1e-3}, "clearance = 0.001 m is invalid: .*r_r/10"),
    ({"contact_damping": -0.1}, "contact_damping = -0.1 is invalid"),
    ({"pocket_damping": -1}, "pocket_damping = -1 is invalid"),
    ({"unbalance": 1e-4}, "unbalance = 0.0001 kg m is invalid with load_mode = 'sine'"),
    ({"load_mode": "wobble"}, "load_mode = 'wobble' is invalid"),
])
def test_bad_engineering_values_get_a_named_error(values, match):
    with pytest.raises(ParameterError, match=match):
        Params.from_dict(values)


def test_clearance_group_by_name_from_text():
    from bearstudy.params import FIELDS

    assert FIELDS["clearance"].parse("clearance", "CN") == pytest.approx(32.5e-6)
    assert FIELDS["clearance"].parse("clearance", "2.5e-5") == pytest.approx(2.5e-5)
    with pytest.raises(ParameterError, match="allowed is"):
        FIELDS["mu_c"].parse("mu_c", "0_001")  # Python's float('0_001') would be 1.0


def test_engineering_variant_is_named_and_the_others_unchanged():
    P = Params.from_dict({}, variant="engineering")
    assert P.variant == "engineering"
    assert P.clearance == CLEARANCE_GROUPS["CN"] and P.ring_gravity and P.load_mode == "constant"
    assert Params().variant == "consistent" and Params().clearance == 0.0
    assert Params.from_dict({}, variant="paper").contact_damping == 0.0
    assert Params(clearance=1e-5).variant == "consistent"  # the switches name it



def test_simulate_with_engineering_variant_uses_its_bearing():
    """simulate(variant=...) sets every preset value, not only the switches (a bug found here:
    the defaults of clearance, damping and load mode used to win over the preset)."""
    from bearstudy import simulate

    ds = simulate(variant="engineering", duration=0.004, settle=0.002, contact_damping=0.3)
    assert ds.attrs["param_clearance"] == CLEARANCE_GROUPS["CN"]
    assert ds.attrs["param_load_mode"] == "constant" and ds.attrs["param_contact_damping"] == 0.3
    ds = simulate(params=Params.from_dict({}, variant="engineering"), variant="paper", duration=0.004,
                  settle=0.002)
    assert ds.attrs["param_clearance"] == 0.0 and ds.attrs["param_friction_sign"] == "paper"
