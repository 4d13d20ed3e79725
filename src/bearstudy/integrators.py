"""Explicit Runge-Kutta integrators in Numba, generic over any jitted ``rhs(t, y, p, dydt)``.

Methods
-------
``rk4``     classical fixed-step RK4 (Kutta 1901), cubic Hermite dense output.
``dp54``    Dormand & Prince (1980) 5(4) with FSAL and its 4th-order dense output (Shampine 1986),
            "fourth-order derivation and fifth-order control accuracy" in the paper's words.
``dop853``  Hairer's DOP853: 8th order, 5th/3rd-order error estimate, 7th-order dense output
            (Hairer, Norsett & Wanner, Solving ODEs I, 2nd ed., Sect II.10).

The Butcher tableaux are data, taken from scipy's ``RK45`` and ``DOP853`` classes (which cite the
same sources) rather than retyped.  The pieces are small module-level jitted functions (one step,
error norm, step-size controller, first step, dense output); status codes leave jitted code and
the Python layer raises.  Sampling: the solution is written at given sample times from the dense
output, whatever steps were taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.integrate as _si
from numba import njit, types

# Every RHS has this signature.  The integrators take it as a first-class function type (a
# function pointer): a dispatcher passed by value would be typed by its identity and stop
# numba's on-disk cache ("dynamic globals"); with explicit types the solver caches once for
# every RHS of this signature.
_f8v = types.float64[::1]
_f8m = types.float64[:, ::1]
RHS_SIG = types.void(types.float64, _f8v, _f8v, _f8v)
RHS_TYPE = types.FunctionType(RHS_SIG)

# ------------------------------------------------------------------ tableaux (data)
METHODS = ("rk4", "dp54", "dop853")
RK4, DP54, DOP853 = 0, 1, 2

STATUS_OK, STATUS_NONFINITE, STATUS_UNDERFLOW, STATUS_BUDGET = 0, 1, 2, 3
STATUS_TEXT = {
    STATUS_NONFINITE: "the state became NaN or Inf",
    STATUS_UNDERFLOW: "the step size fell below the floating-point resolution of t",
    STATUS_BUDGET: "the step budget (max_steps) was spent",
}

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0


@dataclass(frozen=True)
class Tableau:
    order: int
    error_order: int  # order of the embedded error estimate (controller exponent -1/(q+1))
    A: np.ndarray  # (s_ext, s_ext): stages, the FSAL stage, and (DOP853) the dense-output stages
    B: np.ndarray  # (s,)
    C: np.ndarray  # (s_ext,)
    E: np.ndarray  # (s+1,) error weights (DOP853: the 5th-order estimate E5)
    E3: np.ndarray  # (s+1,) DOP853's 3rd-order estimate; empty otherwise
    P: np.ndarray  # dense output: DP54's P (s+1, 4), DOP853's D (4, s_ext); empty for RK4
    n_stages: int


def _rk4() -> Tableau:
    A = np.zeros((5, 5))
    A[1, 0], A[2, 1], A[3, 2] = 0.5, 0.5, 1.0
    B = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
    C = np.array([0.0, 0.5, 0.5, 1.0, 1.0])
    return Tableau(4, 0, A, B, C, np.zeros(0), np.zeros(0), np.zeros((0, 0)), 4)


def _dp54() -> Tableau:
    s = _si.RK45.n_stages
    A = np.zeros((s + 1, s + 1))
    A[:s, :s - 1] = _si.RK45.A
    A[s, :s] = _si.RK45.B  # FSAL
    C = np.append(_si.RK45.C, 1.0)
    return Tableau(5, 4, A, _si.RK45.B.copy(), C, _si.RK45.E.copy(), np.zeros(0),
                   _si.RK45.P.copy(), s)


def _dop853() -> Tableau:
    s = _si.DOP853.n_stages
    n_ext = s + 1 + _si.DOP853.A_EXTRA.shape[0]
    A = np.zeros((n_ext, n_ext))
    A[:s, :s] = _si.DOP853.A
    A[s, :s] = _si.DOP853.B  # FSAL stage
    A[s + 1:, :] = _si.DOP853.A_EXTRA
    C = np.concatenate([_si.DOP853.C, [1.0], _si.DOP853.C_EXTRA])
    return Tableau(8, 7, A, _si.DOP853.B.copy(), C, _si.DOP853.E5.copy(), _si.DOP853.E3.copy(),
                   _si.DOP853.D.copy(), s)


TABLEAUX = {"rk4": _rk4(), "dp54": _dp54(), "dop853": _dop853()}


# ------------------------------------------------------------------ small jitted pieces
@njit(cache=True, inline="always")
def _combine(y, h, coef, count, K, out):
    """out = y + h * sum_r coef[r] K[r] over r < count; contiguous inner loop, zeros skipped."""
    for i in range(y.shape[0]):
        out[i] = y[i]
    _accumulate(h, coef, count, K, out)


@njit(cache=True, inline="always")
def _accumulate(h, coef, count, K, out):
    """out += h * sum_r coef[r] K[r] over r < count."""
    n = out.shape[0]
    for r in range(count):
        a = h * coef[r]
        if a != 0.0:
            for i in range(n):
                out[i] += a * K[r, i]


@njit(types.int64(RHS_TYPE, _f8v, types.float64, _f8v, types.float64, _f8m, _f8v, _f8v,
                  types.int64, _f8m, _f8v, _f8v), cache=True)
def rk_step(rhs, p, t, y, h, A, B, C, n_stages, K, y_new, tmp):
    """One explicit RK step from (t, y) with K[0] = f(t, y) given; writes y_new and the
    stages K[1..s]; K[s] = f(t + h, y_new) (FSAL).  Returns the number of RHS calls."""
    for s in range(1, n_stages):
        _combine(y, h, A[s], s, K, tmp)
        rhs(t + C[s] * h, tmp, p, K[s])
    _combine(y, h, B, n_stages, K, y_new)
    rhs(t + h, y_new, p, K[n_stages])
    return n_stages


@njit(cache=True)
def error_scale(y, y_new, atol, rtol, scale):
    for i in range(y.shape[0]):
        scale[i] = atol[i] + rtol[i] * max(abs(y[i]), abs(y_new[i]))


@njit(cache=True)
def error_norm(K, E, E3, h, scale, n_weights, work5, work3):
    """RMS error norm of the embedded estimate; DOP853's combined 5th/3rd-order form when E3 is
    given (Hairer et al., eq. II.10.15).  Returns (norm, index of the largest component)."""
    n = scale.shape[0]
    work5[:] = 0.0
    _accumulate(1.0, E, n_weights, K, work5)
    dop = E3.shape[0] > 0
    if dop:
        work3[:] = 0.0
        _accumulate(1.0, E3, n_weights, K, work3)
    s5 = 0.0
    s3 = 0.0
    worst = 0
    worst_val = -1.0
    for i in range(n):
        e5 = work5[i] / scale[i]
        s5 += e5 * e5
        if abs(e5) > worst_val or e5 != e5:
            worst_val = abs(e5) if e5 == e5 else np.inf
            worst = i
        if dop:
            e3 = work3[i] / scale[i]
            s3 += e3 * e3
    if dop:
        if s5 == 0.0 and s3 == 0.0:
            return 0.0, worst
        return abs(h) * s5 / np.sqrt((s5 + 0.01 * s3) * n), worst
    return abs(h) * np.sqrt(s5 / n), worst


@njit(cache=True)
def controller(err, exponent, rejected_before):
    """Step-size factor and acceptance from the error norm (err <= 1 accepts)."""
    if err == 0.0:
        return MAX_FACTOR, True
    if err <= 1.0:
        factor = min(MAX_FACTOR, SAFETY * err**exponent)
        if rejected_before:
            factor = min(1.0, factor)
        return factor, True
    if err != err:  # NaN
        return MIN_FACTOR, False
    return max(MIN_FACTOR, SAFETY * err**exponent), False


@njit(types.float64(RHS_TYPE, _f8v, types.float64, _f8v, _f8v, types.int64, _f8v, _f8v,
                    types.float64, types.float64), cache=True)
def first_step(rhs, p, t0, y0, f0, order, atol, rtol, t_span, hmax):
    """Initial step (Hairer et al., Sect II.4)."""
    n = y0.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + rtol[i] * abs(y0[i])
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_span, hmax)
    y1 = y0 + h0 * f0
    f1 = np.empty(n)
    rhs(t0 + h0, y1, p, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + rtol[i] * abs(y0[i])
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100.0 * h0, h1, t_span, hmax)


# ------------------------------------------------------------------ dense output
@njit(types.int64(RHS_TYPE, _f8v, types.int64, types.float64, types.float64, _f8v, _f8v, _f8m,
                  _f8m, _f8v, _f8m, _f8m, _f8v), cache=True)
def dense_prepare(rhs, p, method, t_old, h, y_old, y_new, K, A, C, P, F, tmp):
    """Interpolant coefficients F for the last step.  Returns extra RHS calls (DOP853: 3)."""
    n = y_old.shape[0]
    if method == RK4:  # cubic Hermite from y and f at both ends
        for i in range(n):
            F[0, i] = y_old[i]
            F[1, i] = h * K[0, i]
            F[2, i] = y_new[i]
            F[3, i] = h * K[4, i]
        return 0
    if method == DP54:  # Q = K^T P  (s+1 stages x 4 powers)
        for q in range(P.shape[1]):
            for i in range(n):
                acc = 0.0
                for r in range(P.shape[0]):
                    acc += K[r, i] * P[r, q]
                F[q, i] = acc
        return 0
    # DOP853: three extra stages, then F as in Hairer's contd8
    n_base = K.shape[0] - 3
    for s in range(n_base, K.shape[0]):
        _combine(y_old, h, A[s], s, K, tmp)
        rhs(t_old + C[s] * h, tmp, p, K[s])
    for i in range(n):
        dy = y_new[i] - y_old[i]
        F[0, i] = dy
        F[1, i] = h * K[0, i] - dy
        F[2, i] = 2.0 * dy - h * (K[n_base - 1, i] + K[0, i])
    for q in range(P.shape[0]):
        for i in range(n):
            acc = 0.0
            for r in range(P.shape[1]):
                acc += P[q, r] * K[r, i]
            F[3 + q, i] = h * acc
    return 3


@njit(cache=True)
def dense_eval(method, x, h, y_old, F, out):
    """The interpolant at fraction x of the last step."""
    n = y_old.shape[0]
    if method == RK4:
        h00 = (1.0 + 2.0 * x) * (1.0 - x) ** 2
        h10 = x * (1.0 - x) ** 2
        h01 = x * x * (3.0 - 2.0 * x)
        h11 = x * x * (x - 1.0)
        for i in range(n):
            out[i] = h00 * F[0, i] + h10 * F[1, i] + h01 * F[2, i] + h11 * F[3, i]
    elif method == DP54:
        for i in range(n):
            acc = 0.0
            xp = 1.0
            for q in range(4):
                xp *= x
                acc += F[q, i] * xp
            out[i] = y_old[i] + h * acc
    else:
        for i in range(n):
            acc = 0.0
            for q in range(6, -1, -1):  # Horner in x and (1 - x), Hairer's contd8
                acc += F[q, i]
                acc *= x if (6 - q) % 2 == 0 else (1.0 - x)
            out[i] = y_old[i] + acc


# ------------------------------------------------------------------ the driver
@njit(types.Tuple((types.int64, types.float64, types.float64, types.int64))(
    RHS_TYPE, _f8v, types.int64, types.float64, types.float64, _f8v, _f8v, types.float64,
    _f8m, _f8v, _f8v, _f8v, _f8v, _f8m, types.int64, types.int64, _f8v, _f8v, types.float64,
    types.int64, types.Array(types.int64, 1, "C"), _f8v, _f8v, types.int64, _f8m), cache=True)
def solve(rhs, p, method, t, t_end, y, f, h, A, B, C, E, E3, P, n_stages, error_order,
          atol, rtol, hmax, max_steps, counters, info, sample_times, i_sample, out):
    """Advance (t, y) to t_end in place; f = f(t, y) on entry and exit.

    Fixed steps of h for RK4, adaptive otherwise.  Samples sample_times[i_sample:] that fall in
    (t_old, t_new] of an accepted step are written to out[i].  counters = [accepted, rejected,
    rhs calls] are updated; info = [t, h, component] describes a failure.
    Returns (status, t, h_next, i_sample).
    """
    n = y.shape[0]
    K = np.empty((A.shape[0], n))
    y_new = np.empty(n)
    tmp = np.empty(n)
    scale = np.empty(n)
    work5 = np.empty(n)
    work3 = np.empty(n)
    F = np.empty((7, n))
    adaptive = method != RK4
    exponent = -1.0 / (error_order + 1) if adaptive else 0.0
    n_weights = E.shape[0]
    n_samples = sample_times.shape[0]
    worst = -1
    h_next = h
    for i in range(n):
        K[0, i] = f[i]
    while t < t_end:
        if counters[0] + counters[1] >= max_steps:
            info[0], info[1], info[2] = t, h, -1
            return STATUS_BUDGET, t, h, i_sample
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h_prop = min(h, hmax)
        rejected = False
        nonfinite = False
        while True:
            h_step = h_prop
            if t + h_step * (1.0 + 1e-9) >= t_end:  # land on t_end, no sliver step after it
                h_step = t_end - t
            if h_step < min_step:
                info[0], info[1], info[2] = t, h_step, worst
                if nonfinite:
                    return STATUS_NONFINITE, t, h_step, i_sample
                return STATUS_UNDERFLOW, t, h_step, i_sample
            counters[2] += rk_step(rhs, p, t, y, h_step, A, B, C, n_stages, K, y_new, tmp)
            if not adaptive:
                for i in range(n):
                    if not np.isfinite(y_new[i]) or not np.isfinite(K[n_stages, i]):
                        info[0], info[1], info[2] = t, h_step, i
                        return STATUS_NONFINITE, t, h_step, i_sample
                break
            error_scale(y, y_new, atol, rtol, scale)
            err, worst = error_norm(K, E, E3, h_step, scale, n_weights, work5, work3)
            nonfinite = not np.isfinite(err)
            factor, accept = controller(err, exponent, rejected)
            if accept:
                h_next = h_step * factor
                if h_step < h_prop:  # clipped at t_end: keep the controller's step
                    h_next = max(h_next, h_prop)
                break
            counters[1] += 1
            rejected = True
            info[2] = worst
            h_prop = h_step * factor
            if counters[0] + counters[1] >= max_steps:
                info[0], info[1] = t, h_step
                return STATUS_BUDGET, t, h_step, i_sample
        t_new = t + h_step if h_step < t_end - t else t_end
        counters[0] += 1
        if i_sample < n_samples and sample_times[i_sample] <= t_new:
            counters[2] += dense_prepare(rhs, p, method, t, h_step, y, y_new, K, A, C, P, F, tmp)
            while i_sample < n_samples and sample_times[i_sample] <= t_new:
                x = (sample_times[i_sample] - t) / h_step
                dense_eval(method, x, h_step, y, F, out[i_sample])
                i_sample += 1
        for i in range(n):
            y[i] = y_new[i]
            K[0, i] = K[n_stages, i]
            f[i] = K[n_stages, i]
        t = t_new
        if adaptive:
            h = h_next
    return STATUS_OK, t, h, i_sample
