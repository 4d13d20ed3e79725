"""Integrators on problems with known solutions, and against scipy on the bearing RHS."""

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

from bearstudy import Params, SimulationError, SolverSettings
from bearstudy import integrators as I
from bearstudy import kernels as K
from bearstudy.equilibrium import equilibrium_state
from bearstudy.simulate import integrate


@njit(I.RHS_SIG)
def oscillator(t, y, p, dydt):
    """y'' = -w^2 y, plus a forced linear component y2' = cos(t) * y0 (exact solution known)."""
    w = p[0]
    dydt[0] = y[1]
    dydt[1] = -w * w * y[0]
    dydt[2] = math.cos(t)


@njit(I.RHS_SIG)
def blowup(t, y, p, dydt):
    dydt[0] = y[0] * y[0]  # y = 1/(1 - t): infinite at t = 1


@njit(I.RHS_SIG)
def nan_after(t, y, p, dydt):
    dydt[0] = math.sqrt(p[0] - t)  # NaN once t > p[0]


def exact(t, w=2.0):
    return np.array([np.cos(w * t), -w * np.sin(w * t), np.sin(t)])


def run(method, rhs, p, y0, t_end, rtol=1e-8, atol=1e-12, h=None, hmax=np.inf,
        samples=None, max_steps=10**7, h_floor=0.0, window=I.COLLAPSE_WINDOW, pause_rhs=0):
    tb = I.TABLEAUX[method]
    mid = I.METHODS.index(method)
    y = np.array(y0, float)
    f = np.empty_like(y)
    rhs(0.0, y, p, f)
    n = y.size
    atol_v, rtol_v = np.full(n, atol), np.full(n, rtol)
    if h is None:
        h = I.first_step(rhs, p, 0.0, y, f, tb.order, atol_v, rtol_v, t_end, hmax)
    samples = np.zeros(0) if samples is None else samples
    out = np.zeros((samples.size, n))
    counters = np.zeros(3, np.int64)
    info = np.zeros(3)
    status, t, _, i = I.solve(rhs, p, mid, 0.0, t_end, y, f, h, tb.A, tb.B, tb.C, tb.E, tb.E3,
                              tb.P, tb.n_stages, tb.error_order, atol_v, rtol_v, hmax, max_steps,
                              counters, info, samples, 0, out, h_floor, window, pause_rhs,
                              np.zeros(2))
    return status, y, out, counters, info


P_OSC = np.array([2.0])
Y0 = exact(0.0)


def fixed_step_error(method, h):
    """Global error with constant steps h (adaptive methods: huge atol accepts every step)."""
    if method == "rk4":
        _, y, *_ = run(method, oscillator, P_OSC, Y0, 2.0, h=h)
    else:
        _, y, *_ = run(method, oscillator, P_OSC, Y0, 2.0, rtol=0.0, atol=1e10, h=h, hmax=h)
    return np.max(np.abs(y - exact(2.0)))


@pytest.mark.parametrize("method, order, h", [("rk4", 4, 0.05), ("dp54", 5, 0.05), ("dop853", 8, 0.2)])
def test_observed_order_by_step_halving(method, order, h):
    e1, e2 = fixed_step_error(method, h), fixed_step_error(method, h / 2)
    observed = math.log2(e1 / e2)
    assert abs(observed - order) < 0.35, observed


@pytest.mark.parametrize("method", ["dp54", "dop853"])
def test_error_scales_with_tolerance(method):
    errors = []
    for rtol in (1e-6, 1e-9):
        _, y, *_ = run(method, oscillator, P_OSC, Y0, 10.0, rtol=rtol, atol=rtol * 1e-3)
        errors.append(np.max(np.abs(y - exact(10.0))))
    assert errors[1] < errors[0] / 100  # 1000x tighter tolerance: at least 100x smaller error
    assert errors[0] < 1e-4


@pytest.mark.parametrize("method, tol", [("rk4", 1e-6), ("dp54", 1e-7), ("dop853", 1e-9)])
def test_dense_output_between_steps(method, tol):
    samples = np.linspace(0.0, 5.0, 1001)
    if method == "rk4":
        status, y, out, counters, _ = run(method, oscillator, P_OSC, Y0, 5.0, h=0.01, samples=samples)
    else:
        status, y, out, counters, _ = run(method, oscillator, P_OSC, Y0, 5.0, rtol=1e-10,
                                          atol=1e-12, samples=samples)
    assert status == I.STATUS_OK
    assert counters[0] < samples.size  # samples really fall between steps
    err = np.max(np.abs(out - np.array([exact(t) for t in samples])))
    assert err < tol, err


def test_counters_and_fsal():
    status, y, out, counters, _ = run("dp54", oscillator, P_OSC, Y0, 1.0)
    accepted, rejected, n_rhs = counters
    assert status == I.STATUS_OK and accepted > 0
    assert n_rhs == 6 * (accepted + rejected)  # FSAL: 6 new evaluations per attempt, not 7


def test_step_underflow_and_nonfinite_are_reported():
    status, y, out, counters, info = run("dop853", blowup, np.zeros(1), [1.0], 2.0)
    assert status in (I.STATUS_UNDERFLOW, I.STATUS_NONFINITE)
    assert 0.99 < info[0] < 1.0 + 1e-6  # fails at the singularity
    status, *_ = run("rk4", nan_after, np.array([0.5]), [0.0], 1.0, h=0.01)
    assert status == I.STATUS_NONFINITE


def test_step_budget():
    status, y, out, counters, info = run("dop853", oscillator, P_OSC, Y0, 100.0, rtol=1e-12,
                                         atol=1e-14, max_steps=50)
    assert status == I.STATUS_BUDGET and counters[0] + counters[1] == 50


def test_agrees_with_scipy_dop853_on_bearing_rhs():
    params = Params()
    p = params.to_array()
    y0 = equilibrium_state(params)
    t_end = 2e-4
    settings = SolverSettings(duration=t_end, settle=0.0, sample_rate=2 / t_end)
    times, states, stats = integrate(params, settings, y0=y0)
    ref = solve_ivp(lambda t, y: K.rhs_numpy_call(t, y, p), (0.0, times[-1]), y0,
                    method="DOP853", rtol=1e-12,
                    atol=SolverSettings().tighter(1e4).tolerances(params.Z)[0])
    atol, _ = settings.tolerances(params.Z)
    scaled = np.abs(states[-1] - ref.y[:, -1]) / (atol + 1e-7 * np.abs(ref.y[:, -1]))
    assert np.max(scaled) < 100, K.state_names(params.Z)[int(np.argmax(scaled))]


def test_simulation_error_names_time_step_and_component():
    # the absolute pocket reading of Eqs 8/11 drives rollers with megnewtons: it cannot run
    params = Params(pocket_angle="absolute")
    settings = SolverSettings(duration=1e-3, settle=0.0, max_steps=2000, initial="zero")
    with pytest.raises(SimulationError) as err:
        integrate(params, settings)
    msg = str(err.value)
    assert "t = " in msg and "step h = " in msg and "offending components" in msg
    assert err.value.t >= 0 and err.value.h > 0


# ------------------------------------------------------------------ tableaux as data
@pytest.mark.parametrize("method, cls", [("dp54", "RK45"), ("dop853", "DOP853")])
def test_tableaux_are_scipys_to_the_bit(method, cls):
    import scipy.integrate as si

    ref = getattr(si, cls)
    tb = I.TABLEAUX[method]
    s = ref.n_stages
    assert (tb.order, tb.error_order, tb.n_stages) == (ref.order, ref.error_estimator_order, s)
    same = np.testing.assert_array_equal
    same(tb.B, ref.B)
    same(tb.A[s, :s], ref.B)  # the FSAL stage
    if method == "dp54":
        same(tb.A[:s, :s - 1], ref.A)
        same(tb.C[:s], ref.C)
        same(tb.E, ref.E)
        same(tb.P, ref.P)
    else:
        same(tb.A[:s, :s], ref.A)
        same(tb.A[s + 1:], ref.A_EXTRA)
        same(tb.C, np.concatenate([ref.C, [1.0], ref.C_EXTRA]))
        same(tb.E, ref.E5)
        same(tb.E3, ref.E3)
        same(tb.P, ref.D)


def test_integrators_do_not_load_scipy_integrate():
    import subprocess
    import sys

    code = "import sys, bearstudy.integrators; print('scipy.integrate' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------ pauses and collapse
@pytest.mark.parametrize("method", ["rk4", "dp54", "dop853"])
def test_a_paused_solve_resumes_to_the_bit(method):
    tb = I.TABLEAUX[method]
    mid = I.METHODS.index(method)
    samples = np.linspace(0.0, 3.0, 301)
    runs = []
    for pause in (0, 1):  # 1: back to the caller after every accepted step
        y = Y0.copy()
        f = np.empty(3)
        oscillator(0.0, y, P_OSC, f)
        atol, rtol = np.full(3, 1e-12), np.full(3, 1e-8)
        out = np.zeros((samples.size, 3))
        counters, info, watch = np.zeros(3, np.int64), np.zeros(3), np.zeros(2)
        t, h, i, calls = 0.0, 0.01, 0, 0
        status = I.STATUS_PAUSED
        while status == I.STATUS_PAUSED:
            status, t, h, i = I.solve(oscillator, P_OSC, mid, t, 3.0, y, f, h, tb.A, tb.B, tb.C, tb.E,
                                      tb.E3, tb.P, tb.n_stages, tb.error_order, atol, rtol, np.inf,
                                      10**7, counters, info, samples, i, out, 0.0, 1, pause, watch)
            calls += 1
        assert status == I.STATUS_OK and t == 3.0
        runs.append((y, out, counters, calls))
    (y0, out0, c0, calls0), (y1, out1, c1, calls1) = runs
    assert calls0 == 1 and calls1 > 5  # it really paused, and went on
    np.testing.assert_array_equal(y1, y0)
    np.testing.assert_array_equal(out1, out0)
    np.testing.assert_array_equal(c1, c0)


@pytest.mark.parametrize("method", ["dp54", "dop853"])
def test_collapse_is_progress_below_the_floor_per_attempt(method):
    # the oscillator at a step capped at hmax: a run whose steps stay below h_floor over a
    # window is stopped as collapsed, one just above the floor runs to the end
    floor, window = 1e-3, 200
    status, y, out, counters, info = run(method, oscillator, P_OSC, Y0, 2.0, h=0.5 * floor,
                                         hmax=0.5 * floor, h_floor=floor, window=window)
    assert status == I.STATUS_COLLAPSE
    assert counters[0] + counters[1] == window  # at the end of the first window
    assert info[0] == pytest.approx(window * 0.5 * floor) and info[1] == pytest.approx(0.5 * floor)
    assert 0 <= info[2] < 3
    status, y, *_ = run(method, oscillator, P_OSC, Y0, 2.0, h=1.5 * floor, hmax=1.5 * floor,
                        h_floor=floor, window=window)
    assert status == I.STATUS_OK
    np.testing.assert_allclose(y, exact(2.0), atol=1e-6)


def test_collapse_floor_is_the_models_fastest_time_scale():
    # the oscillator's eigenvalues are +-2i and 0: |lambda|_max = 2
    typical, rel = np.full(3, 1e-8), np.ones(3, bool)
    assert I.fastest_rate(oscillator, P_OSC, 0.0, Y0, typical, rel) == pytest.approx(2.0, rel=1e-6)
    assert I.collapse_floor(oscillator, P_OSC, 0.0, Y0, typical, rel) == pytest.approx(
        I.COLLAPSE_FRACTION / 2.0, rel=1e-6)
    # a Jacobian that cannot be formed switches the check off rather than cutting a run
    assert I.collapse_floor(nan_after, np.array([-1.0]), 0.0, np.zeros(1), np.ones(1),
                            np.ones(1, bool)) == 0.0
