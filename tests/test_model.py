"""Physics checks of the model against references nobody here wrote, and the variant decisions
of docs/model.md (a)-(g)."""

import math

import numpy as np
import pytest
from reference import Reference
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from bearstudy import Params, SolverSettings
from bearstudy import kernels as K
from bearstudy.equilibrium import equilibrium_state, static_state, zero_state
from bearstudy.simulate import integrate

Z = 13
NQ = 3 * Z + 5


def random_state(params, rng):
    y = equilibrium_state(params) if params.pocket_angle == "own_pocket" else zero_state(params)
    y[:NQ] += rng.normal(0, 1, NQ) * np.r_[np.full(Z, 1.0), np.full(Z, 1e-7), np.full(Z, 3e-8),
                                             np.full(2, 3e-8), [1e-7], np.full(2, 3e-8)]
    y[NQ:] *= 1 + rng.normal(0, 0.01, NQ)
    y[NQ:] += rng.normal(0, 1e-3, NQ)
    return y


@pytest.mark.parametrize("variant", ["consistent", "paper"])
def test_jitted_kernel_matches_numpy_reference(variant):
    rng = np.random.default_rng(1)
    for load_mode, ring_gravity in (("sine", False), ("constant", True)):
        params = Params.from_dict({"load_mode": load_mode, "ring_gravity": ring_gravity,
                                   "gravity": 2.0}, variant=variant)
        ref, p = Reference(params), params.to_array()
        for _ in range(20):
            y, t = random_state(params, rng), rng.uniform(0, 0.5)
            expected = ref.rhs(t, y)
            got = K.rhs_numpy_call(t, y, p)
            np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_pure_rolling_speeds_match_classical_bearing_kinematics():
    """Eqs 31, 33 against the textbook cage (FTF) and roller spin (BSF) formulas (Harris,
    Rolling Bearing Analysis, ch. 7): D = 2 r_r, d_m = 2 r_m, contact angle 0."""
    for speed in (500.0, 3000.0, 12000.0):
        P = Params(speed=speed)
        f_s = speed / 60
        D, dm = 2 * P.r_r, 2 * P.r_m
        ftf = f_s / 2 * (1 - D / dm)
        bsf_rel = dm / (2 * D) * f_s * (1 - (D / dm) ** 2)  # spin relative to the cage
        assert P.cage_pure / (2 * math.pi) == pytest.approx(ftf, rel=1e-12)
        assert P.spin_pure / (2 * math.pi) == pytest.approx(bsf_rel, rel=1e-12)
        assert P.frequencies["bpfo"] == pytest.approx(Z / 2 * f_s * (1 - D / dm), rel=1e-12)
        assert P.frequencies["bpfi"] == pytest.approx(Z / 2 * f_s * (1 + D / dm), rel=1e-12)


def test_no_slip_at_pure_rolling_speeds():
    """Eqs 14 and 20 vanish at the speeds of Eqs 31 and 33: no traction at the equilibrium."""
    P = Params(load_mode="constant")
    y = equilibrium_state(P)
    forces = np.empty((1, K.N_ROLLER_FORCES, Z))
    K.observe(np.zeros(1), y[None, :].copy(), P.to_array(), np.empty((1, y.size)), forces)
    assert np.all(forces[0, 1] > 0)  # every roller is loaded on the outer race
    np.testing.assert_allclose(forces[0, 2:4], 0.0, atol=1e-12)  # F_i = F_o = 0 (to round-off)


def test_simulated_speeds_stay_near_pure_rolling():
    ds_settings = SolverSettings(duration=0.03, settle=0.01)
    from bearstudy import simulate

    ds = simulate(settings=ds_settings)
    assert abs(float(ds.cage_slip_rate)) < 0.1
    assert abs(float(ds.roller_slip_rate)) < 0.1


def test_static_load_distribution_matches_classical_line_contact_theory():
    """Zero-clearance line contact (Harris, Rolling Bearing Analysis, ch. 6): with rigid rings,
    each roller's load is Q_j = K_n (delta_r . e_r)^(10/9), with the two contacts in series,
    K_n = (k_i^-0.9 + k_o^-0.9)^(-10/9), and the loads balance F_r.  Stribeck: Q_max ~ 4.08 F_r/Z."""
    F_r = 500.0
    P = Params(load=F_r, gravity=0.0)
    y = static_state(P)
    forces = np.empty((1, K.N_ROLLER_FORCES, Z))
    K.observe(np.zeros(1), y[None, :].copy(), P.to_array(), np.empty((1, y.size)), forces)
    Pi, Po = forces[0, 0], forces[0, 1]
    np.testing.assert_allclose(Pi, Po, atol=1e-9 * F_r)  # roller in radial equilibrium
    beta = 2 * np.pi * np.arange(Z) / Z
    Kn = (P.k_i ** -0.9 + P.k_o ** -0.9) ** (-10 / 9)

    def balance(u):  # classical: rigid rings, relative displacement u (in micrometres)
        delta = np.clip((u[0] * np.cos(beta) + u[1] * np.sin(beta)) * 1e-6, 0, None)
        Q = Kn * delta ** (10 / 9)
        return [np.sum(Q * np.cos(beta)), np.sum(Q * np.sin(beta)) + F_r]

    u = fsolve(balance, [0.0, -1.0], xtol=1e-14) * 1e-6
    delta = np.clip(u[0] * np.cos(beta) + u[1] * np.sin(beta), 0, None)
    Q = Kn * delta ** (10 / 9)
    np.testing.assert_allclose(Pi, Q, rtol=1e-6, atol=1e-6 * F_r)
    rel = np.array([y[3 * Z] - y[3 * Z + 3], y[3 * Z + 1] - y[3 * Z + 4]])
    np.testing.assert_allclose(rel, u, rtol=1e-6)
    assert Z * Pi.max() / F_r == pytest.approx(4.08, rel=0.03)  # Stribeck's constant
    # the pedestal carries F_r: k y_o = -F_r
    assert P.k * y[3 * Z + 4] == pytest.approx(-F_r, rel=1e-6)


def energy_run(params, y0, t_end, rtol=1e-11):
    """Integrate the reference with the work of the non-potential terms as an extra state."""
    ref = Reference(params)

    def f(t, z):
        return np.append(ref.rhs(t, z[:-1]), ref.nonpotential_power(t, z[:-1]))

    sol = solve_ivp(f, (0, t_end), np.append(y0, 0.0), method="DOP853", rtol=rtol,
                    atol=np.append(SolverSettings().tighter(1e4).tolerances(params.Z)[0], 1e-16))
    z = sol.y[:, -1]
    return ref.energy(0.0, y0), ref.energy(t_end, z[:-1]), z[-1]


def test_energy_conserved_without_rotation_friction_and_damping():
    """No rotation, no damping, no friction, no gravity: the consistent model is conservative.
    Integrated with the jitted kernel and DOP853; energy from the reference."""
    P = Params(speed=0.0, c=0.0, mu_c=0.0, mu_max=0.0, gravity=0.0, load=0.0)
    y0 = zero_state(P)
    y0[3 * Z], y0[3 * Z + 1], y0[3 * Z + 4] = 2e-7, -3e-7, 1e-7  # rings displaced
    y0[NQ + 3 * Z + 3] = 1e-4
    ref = Reference(P)
    E0 = ref.energy(0.0, y0)
    drift = []
    for rtol, atol_scale in ((1e-10, 1e-3), (1e-12, 1e-5)):
        settings = SolverSettings(duration=5e-3, settle=0.0, sample_rate=20000, rtol=rtol,
                                  atol_scale=atol_scale)
        times, states, _ = integrate(P, settings, y0=y0)
        E = np.array([ref.energy(t, s) for t, s in zip(times, states, strict=False)])
        drift.append(np.max(np.abs(E - E0)) / E0)
    kinetic_and_pedestal = 0.5 * P.m_out * 1e-8 + 0.5 * P.k * 1e-14
    assert E0 > 2 * kinetic_and_pedestal  # the contacts really store energy
    assert drift[1] < drift[0] / 10  # the drift is the integrator's: it shrinks with tolerance
    assert drift[1] < 1e-7


@pytest.mark.parametrize("outer_contact, closes", [("relative", True), ("paper", False)])
def test_energy_balance_with_rotation(outer_contact, closes):
    """With rotation, friction and damping: E(t) - E(0) = work of the non-potential terms, for
    the consistent Eq 24.  Eq 24 as printed (Gamma_o = d_j) makes the outer contact force act on
    the ring without a potential: the balance does not close (docs/model.md (d)).  0.1 ms (4400
    steps of the NumPy reference, ~5 s; 1 ms took 100-300 s, its step count growing faster than
    the time): the consistent balance closes to 2e-9 of the change, the printed one misses by 21 %."""
    P = Params(outer_contact=outer_contact, load_mode="constant", load=50.0)
    y0 = equilibrium_state(P)
    y0[3 * Z + 1] -= 2e-8  # start off equilibrium so that every term works
    y0[NQ:NQ + Z] *= 0.999
    E0, E1, W = energy_run(P, y0, 1e-4)
    change = abs(E1 - E0)
    residual = abs(E1 - E0 - W)
    assert change > 1e-7  # the energy really changes
    if closes:
        assert residual < 1e-4 * change
    else:
        assert residual > 0.01 * change


def test_eq5_literal_angle_drifts_with_time():
    """(a) beta_j = 2 pi (j-1)/Z + w_dot t (as printed) turns a speed ripple into an angle error
    that grows with t; the integrated angle does not."""
    for beta, grows in (("integrated", False), ("paper", True)):
        P = Params(beta=beta, load_mode="constant", load=100)
        y = equilibrium_state(P)
        y[NQ + Z:NQ + 2 * Z] *= 1 + 1e-4  # a 0.01 % ripple in the revolution speed
        p = P.to_array()
        f = [K.rhs_numpy_call(t, y, p)[NQ + 3 * Z + 1] for t in (0.0, 0.1, 1.0)]
        spread = np.ptp(f) / abs(f[0])
        assert (spread > 0.01) == grows, (beta, spread)


def test_pocket_angle_must_be_measured_from_own_pocket():
    """(b) Read literally, Eqs 8/11 compare absolute angles, so roller j feels
    k_c r_m 2 pi (j-1)/Z: megenewtons at rest."""
    p_own, p_abs = Params().to_array(), Params(pocket_angle="absolute").to_array()
    y = equilibrium_state(Params())
    forces = np.empty((1, K.N_ROLLER_FORCES, Z))
    for p, limit in ((p_own, 1.0), (p_abs, None)):
        K.observe(np.zeros(1), y[None, :].copy(), p, np.empty((1, y.size)), forces)
        pocket = forces[0, 4] + forces[0, 5]
        if limit:
            assert pocket.max() < limit
        else:
            assert pocket.max() > 1e6


@pytest.mark.parametrize("sign, toward", [("toward_rolling", True), ("paper", False)])
def test_traction_sign_drives_toward_or_away_from_pure_rolling(sign, toward):
    """(c) With Eqs 13/19 as printed, traction pushes the spin away from pure rolling."""
    P = Params(friction_sign=sign)
    y0 = equilibrium_state(P)
    y0[NQ:NQ + Z] *= 0.99  # 1 % spin deficit
    t, st, _ = integrate(P, SolverSettings(duration=0.01, settle=0.0, sample_rate=1000), y0=y0)
    slip = (P.spin_pure - st[:, NQ:NQ + Z].mean(axis=1)) / P.spin_pure
    assert (slip[-1] < 0.5 * slip[0]) if toward else (slip[-1] > 2 * slip[0])


def test_roller_inertia_solid_cylinder():
    """(e) Eq 1 with m r_r^2 (paper) against m r_r^2/2 (solid cylinder): half the inertia, twice
    the spin acceleration for the same torque."""
    y = equilibrium_state(Params())
    y[NQ:NQ + Z] *= 0.99
    a_solid = K.rhs_numpy_call(0.0, y, Params().to_array())[NQ:NQ + Z]
    a_paper = K.rhs_numpy_call(0.0, y, Params(roller_inertia="paper").to_array())[NQ:NQ + Z]
    np.testing.assert_allclose(a_solid, 2 * a_paper, rtol=1e-12)


def test_equilibrium_start_is_quiet_and_zero_start_rings():
    """(f) The equilibrium start has every acceleration but the (cage-friction) spin at zero;
    from zero displacements the contacts ring at ~100 kHz."""
    P = Params()
    p = P.to_array()
    a = K.rhs_numpy_call(0.0, equilibrium_state(P), p)[NQ + Z:]
    assert np.max(np.abs(a)) < 1e-3
    settings = SolverSettings(duration=2e-3, settle=0.0, sample_rate=1e6)
    ptp = {}
    for initial in ("equilibrium", "zero"):
        _, st, _ = integrate(P, settings, y0=None if initial == "equilibrium" else zero_state(P))
        # high-frequency content: second difference of d_j at 1 MHz
        ptp[initial] = np.ptp(np.diff(st[:, 2 * Z:3 * Z], 2, axis=0), axis=0).max()
    assert ptp["zero"] > 10 * ptp["equilibrium"]


@pytest.mark.parametrize("slip_speed, decays", [("roller", True), ("cage", False)])
def test_pocket_mode_damped_only_with_roller_revolution_speed(slip_speed, decays):
    """(g) Eqs 14/20 with the cage speed give the roller-pocket oscillation no damping; with the
    roller's own revolution speed the traction damps it."""
    P = Params(slip_speed=slip_speed)
    y0 = equilibrium_state(P)
    y0[Z] += 1e-8
    t, st, _ = integrate(P, SolverSettings(duration=0.03, settle=0.0, sample_rate=2e5), y0=y0)
    rel = st[:, Z] - st[:, 3 * Z + 2]
    n = len(t) // 10
    ratio = np.ptp(rel[-n:]) / np.ptp(rel[:n])
    assert (ratio < 0.6) if decays else (ratio > 0.85), ratio
