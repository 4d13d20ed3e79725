"""Explicit Runge-Kutta integrators in Numba, generic over any jitted ``rhs(t, y, p, dydt)``.

Methods
-------
``rk4``     classical fixed-step RK4 (Kutta 1901), cubic Hermite dense output.
``dp54``    Dormand & Prince (1980) 5(4) with FSAL and its 4th-order dense output (Shampine 1986),
            "fourth-order derivation and fifth-order control accuracy" in the paper's words.
``dop853``  Hairer's DOP853: 8th order, 5th/3rd-order error estimate, 7th-order dense output
            (Hairer, Norsett & Wanner, Solving ODEs I, 2nd ed., Sect II.10).

The Butcher tableaux are data in this module, with their sources (a test checks them against
scipy's ``RK45`` and ``DOP853``, which cite the same sources).  The pieces are small module-level
jitted functions (one step, error norm, step-size controller, first step, dense output); status
codes leave jitted code and the Python layer raises.  Sampling: the solution is written at given
sample times from the dense output, whatever steps were taken.

``solve`` returns to its caller every ``pause_rhs`` RHS calls (``STATUS_PAUSED``, resumable to
the bit), so that Python sees Ctrl-C within a fraction of a second however small the step; and
it stops a run whose step has collapsed (``STATUS_COLLAPSE``): one that advances less than
``h_floor`` per step attempt on average over ``window`` attempts.  ``collapse_floor`` sets
``h_floor`` from the model's fastest time scale (docs/reproduction.md, "Cost").

``solve`` and ``first_step`` release the GIL (``nogil=True``): the members of an ensemble
(``bearstudy.ensemble``) integrate in threads of one process, each on its own arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, types

from . import jitcache  # noqa: F401  (Numba's cache directory, before any cached function)

# Every RHS has this signature.  The integrators take it as a first-class function type (a
# function pointer): a dispatcher passed by value would be typed by its identity and stop
# numba's on-disk cache ("dynamic globals"); with explicit types the solver caches once for
# every RHS of this signature.
_f8v = types.float64[::1]
_f8m = types.float64[:, ::1]
RHS_SIG = types.void(types.float64, _f8v, _f8v, _f8v)
RHS_TYPE = types.FunctionType(RHS_SIG)

# ------------------------------------------------------------------ tableaux (data)
# The coefficients are data, written out here so that importing the integrators does not load
# scipy.integrate (about 1 s); tests/test_integrators.py checks that they equal scipy's RK45 and
# DOP853 (which cite the same sources) to the last bit.
METHODS = ("rk4", "dp54", "dop853")
RK4, DP54, DOP853 = 0, 1, 2

# Dormand & Prince 5(4): J. R. Dormand, P. J. Prince, "A family of embedded Runge-Kutta formulae",
# J. Comput. Appl. Math. 6 (1980) 19-26, Table 2 (RK5(4)7M); the dense output P is Shampine's
# quartic with the optimum c_6 (L. F. Shampine, "Some practical Runge-Kutta formulas", Math. Comp.
# 46 (1986) 135-150).  Rows of A are stages, columns the earlier stages they use.
_DP54_C = [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1]
_DP54_A = [
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
]
_DP54_B = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
_DP54_E = [-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40]
_DP54_P = [
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
]

# DOP853: E. Hairer, S. P. Norsett, G. Wanner, Solving Ordinary Differential Equations I, 2nd ed.
# (Springer 1993), Sect II.10 (Dormand & Prince's 8(5,3) pair with its 7th-order dense output);
# the digits are those of Hairer's Fortran code dop853.f (as transcribed in scipy's
# dop853_coefficients.py).  Stages 0-11 are the method, 12 the FSAL stage f(t + h, y_new), 13-15
# the extra stages of the dense output.  A: {(stage, earlier stage): coefficient}.
_DOP853_C = [
    0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510, 0.281649658092772603273242802490,
    0.333333333333333333333333333333, 0.25, 0.307692307692307692307692307692,
    0.651282051282051282051282051282, 0.6, 0.857142857142857142857142857142, 1.0, 1.0, 0.1, 0.2,
    0.777777777777777777777777777778]
_DOP853_A = {
    (1, 0): 5.26001519587677318785587544488e-2,
    (2, 0): 1.97250569845378994544595329183e-2, (2, 1): 5.91751709536136983633785987549e-2,
    (3, 0): 2.95875854768068491816892993775e-2, (3, 2): 8.87627564304205475450678981324e-2,
    (4, 0): 2.41365134159266685502369798665e-1, (4, 2): -8.84549479328286085344864962717e-1,
    (4, 3): 9.24834003261792003115737966543e-1,
    (5, 0): 3.7037037037037037037037037037e-2, (5, 3): 1.70828608729473871279604482173e-1,
    (5, 4): 1.25467687566822425016691814123e-1,
    (6, 0): 3.7109375e-2, (6, 3): 1.70252211019544039314978060272e-1,
    (6, 4): 6.02165389804559606850219397283e-2, (6, 5): -1.7578125e-2,
    (7, 0): 3.70920001185047927108779319836e-2, (7, 3): 1.70383925712239993810214054705e-1,
    (7, 4): 1.07262030446373284651809199168e-1, (7, 5): -1.53194377486244017527936158236e-2,
    (7, 6): 8.27378916381402288758473766002e-3,
    (8, 0): 6.24110958716075717114429577812e-1, (8, 3): -3.36089262944694129406857109825,
    (8, 4): -8.68219346841726006818189891453e-1, (8, 5): 2.75920996994467083049415600797e1,
    (8, 6): 2.01540675504778934086186788979e1, (8, 7): -4.34898841810699588477366255144e1,
    (9, 0): 4.77662536438264365890433908527e-1, (9, 3): -2.48811461997166764192642586468,
    (9, 4): -5.90290826836842996371446475743e-1, (9, 5): 2.12300514481811942347288949897e1,
    (9, 6): 1.52792336328824235832596922938e1, (9, 7): -3.32882109689848629194453265587e1,
    (9, 8): -2.03312017085086261358222928593e-2,
    (10, 0): -9.3714243008598732571704021658e-1, (10, 3): 5.18637242884406370830023853209,
    (10, 4): 1.09143734899672957818500254654, (10, 5): -8.14978701074692612513997267357,
    (10, 6): -1.85200656599969598641566180701e1, (10, 7): 2.27394870993505042818970056734e1,
    (10, 8): 2.49360555267965238987089396762, (10, 9): -3.0467644718982195003823669022,
    (11, 0): 2.27331014751653820792359768449, (11, 3): -1.05344954667372501984066689879e1,
    (11, 4): -2.00087205822486249909675718444, (11, 5): -1.79589318631187989172765950534e1,
    (11, 6): 2.79488845294199600508499808837e1, (11, 7): -2.85899827713502369474065508674,
    (11, 8): -8.87285693353062954433549289258, (11, 9): 1.23605671757943030647266201528e1,
    (11, 10): 6.43392746015763530355970484046e-1,
    # stage 12: the weights B of the 8th-order solution (FSAL)
    (12, 0): 5.42937341165687622380535766363e-2, (12, 5): 4.45031289275240888144113950566,
    (12, 6): 1.89151789931450038304281599044, (12, 7): -5.8012039600105847814672114227,
    (12, 8): 3.1116436695781989440891606237e-1, (12, 9): -1.52160949662516078556178806805e-1,
    (12, 10): 2.01365400804030348374776537501e-1, (12, 11): 4.47106157277725905176885569043e-2,
    # stages 13-15: dense output
    (13, 0): 5.61675022830479523392909219681e-2, (13, 6): 2.53500210216624811088794765333e-1,
    (13, 7): -2.46239037470802489917441475441e-1, (13, 8): -1.24191423263816360469010140626e-1,
    (13, 9): 1.5329179827876569731206322685e-1, (13, 10): 8.20105229563468988491666602057e-3,
    (13, 11): 7.56789766054569976138603589584e-3, (13, 12): -8.298e-3,
    (14, 0): 3.18346481635021405060768473261e-2, (14, 5): 2.83009096723667755288322961402e-2,
    (14, 6): 5.35419883074385676223797384372e-2, (14, 7): -5.49237485713909884646569340306e-2,
    (14, 10): -1.08347328697249322858509316994e-4, (14, 11): 3.82571090835658412954920192323e-4,
    (14, 12): -3.40465008687404560802977114492e-4, (14, 13): 1.41312443674632500278074618366e-1,
    (15, 0): -4.28896301583791923408573538692e-1, (15, 5): -4.69762141536116384314449447206,
    (15, 6): 7.68342119606259904184240953878, (15, 7): 4.06898981839711007970213554331,
    (15, 8): 3.56727187455281109270669543021e-1, (15, 12): -1.39902416515901462129418009734e-3,
    (15, 13): 2.9475147891527723389556272149, (15, 14): -9.15095847217987001081870187138,
}
# error estimates (Hairer et al., eq. II.10.15): E5 of the 5th-order, and E3 = B - BHH of the
# 3rd-order embedded solution (BHH: dop853.f's bhh1, bhh2, bhh3 at stages 0, 8, 11)
_DOP853_E5 = {0: 0.1312004499419488073250102996e-1, 5: -0.1225156446376204440720569753e+1,
              6: -0.4957589496572501915214079952, 7: 0.1664377182454986536961530415e+1,
              8: -0.3503288487499736816886487290, 9: 0.3341791187130174790297318841,
              10: 0.8192320648511571246570742613e-1, 11: -0.2235530786388629525884427845e-1}
_DOP853_BHH = {0: 0.244094488188976377952755905512, 8: 0.733846688281611857341361741547,
               11: 0.220588235294117647058823529412e-1}
# dense output: the last four rows of Hairer's contd8 coefficients (d4j..d7j), over all 16 stages
_DOP853_D = {
    0: {0: -0.84289382761090128651353491142e+1, 5: 0.56671495351937776962531783590,
        6: -0.30689499459498916912797304727e+1, 7: 0.23846676565120698287728149680e+1,
        8: 0.21170345824450282767155149946e+1, 9: -0.87139158377797299206789907490,
        10: 0.22404374302607882758541771650e+1, 11: 0.63157877876946881815570249290,
        12: -0.88990336451333310820698117400e-1, 13: 0.18148505520854727256656404962e+2,
        14: -0.91946323924783554000451984436e+1, 15: -0.44360363875948939664310572000e+1},
    1: {0: 0.10427508642579134603413151009e+2, 5: 0.24228349177525818288430175319e+3,
        6: 0.16520045171727028198505394887e+3, 7: -0.37454675472269020279518312152e+3,
        8: -0.22113666853125306036270938578e+2, 9: 0.77334326684722638389603898808e+1,
        10: -0.30674084731089398182061213626e+2, 11: -0.93321305264302278729567221706e+1,
        12: 0.15697238121770843886131091075e+2, 13: -0.31139403219565177677282850411e+2,
        14: -0.93529243588444783865713862664e+1, 15: 0.35816841486394083752465898540e+2},
    2: {0: 0.19985053242002433820987653617e+2, 5: -0.38703730874935176555105901742e+3,
        6: -0.18917813819516756882830838328e+3, 7: 0.52780815920542364900561016686e+3,
        8: -0.11573902539959630126141871134e+2, 9: 0.68812326946963000169666922661e+1,
        10: -0.10006050966910838403183860980e+1, 11: 0.77771377980534432092869265740,
        12: -0.27782057523535084065932004339e+1, 13: -0.60196695231264120758267380846e+2,
        14: 0.84320405506677161018159903784e+2, 15: 0.11992291136182789328035130030e+2},
    3: {0: -0.25693933462703749003312586129e+2, 5: -0.15418974869023643374053993627e+3,
        6: -0.23152937917604549567536039109e+3, 7: 0.35763911791061412378285349910e+3,
        8: 0.93405324183624310003907691704e+2, 9: -0.37458323136451633156875139351e+2,
        10: 0.10409964950896230045147246184e+3, 11: 0.29840293426660503123344363579e+2,
        12: -0.43533456590011143754432175058e+2, 13: 0.96324553959188282948394950600e+2,
        14: -0.39177261675615439165231486172e+2, 15: -0.14972683625798562581422125276e+3},
}

STATUS_OK, STATUS_NONFINITE, STATUS_UNDERFLOW, STATUS_BUDGET = 0, 1, 2, 3
STATUS_COLLAPSE, STATUS_PAUSED = 4, 5
STATUS_TEXT = {
    STATUS_NONFINITE: "the state became NaN or Inf",
    STATUS_UNDERFLOW: "the step size fell below the floating-point resolution of t",
    STATUS_BUDGET: "the step budget (max_steps) was spent",
    STATUS_COLLAPSE: "the step collapsed (the run advanced less than h_floor per step attempt, on "
                     "average over a window of attempts: far below the model's fastest time scale)",
}

#: the step has collapsed when a run advances less than this fraction of the model's fastest time
#: scale 1/|lambda|_max per attempt, on average over ``COLLAPSE_WINDOW`` attempts (|lambda|_max
#: = 7.8e5 s-1 at every grid point, the 124.6 kHz collective pocket mode: h_floor = 1.3e-9 s, a
#: step that resolves that mode with 5000 steps per period; docs/reproduction.md, "Cost")
COLLAPSE_FRACTION = 1e-3
COLLAPSE_WINDOW = 10_000
#: RHS calls between two returns of ``solve`` to Python (about 0.1 s at 1 us per call)
PAUSE_RHS = 100_000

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
    s = 6
    A = np.zeros((s + 1, s + 1))
    A[:s, :s - 1] = np.array(_DP54_A, dtype=float)
    B = np.array(_DP54_B, dtype=float)
    A[s, :s] = B  # FSAL
    C = np.append(np.array(_DP54_C, dtype=float), 1.0)
    return Tableau(5, 4, A, B, C, np.array(_DP54_E, dtype=float), np.zeros(0),
                   np.array(_DP54_P, dtype=float), s)


def _dop853() -> Tableau:
    s, n_ext = 12, 16
    A = np.zeros((n_ext, n_ext))
    for (row, col), value in _DOP853_A.items():
        A[row, col] = value
    B = A[s, :s].copy()
    E5 = np.zeros(s + 1)
    for col, value in _DOP853_E5.items():
        E5[col] = value
    E3 = np.zeros(s + 1)
    E3[:-1] = B
    for col, value in _DOP853_BHH.items():
        E3[col] -= value
    D = np.zeros((4, n_ext))
    for row, cols in _DOP853_D.items():
        for col, value in cols.items():
            D[row, col] = value
    return Tableau(8, 7, A, B, np.array(_DOP853_C, dtype=float), E5, E3, D, s)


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


# rk_step and dense_prepare are called from ``solve`` only: compiled into it (no signature of their
# own, so importing this module loads two cached functions fewer)
@njit(cache=True)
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
def error_norm(K, E, E3, h, y, y_new, atol, rtol, scale, n_weights, work5, work3):
    """RMS error norm of the embedded estimate; DOP853's combined 5th/3rd-order form when E3 is
    given (Hairer et al., eq. II.10.15).  Leaves the scale atol + rtol max(|y|, |y_new|) in
    ``scale`` and the scaled 5th-order estimate in ``work5`` (``worst_component`` reads it).
    One pass over the stages for both estimates, the divisions in a loop of their own (it
    vectorises); every element sees the same operations in the same order as one pass per sum."""
    n = scale.shape[0]
    dop = E3.shape[0] > 0
    for i in range(n):
        work5[i] = 0.0
    if dop:
        for i in range(n):
            work3[i] = 0.0
    for r in range(n_weights):
        a5 = E[r]
        a3 = E3[r] if dop else 0.0
        if a5 != 0.0 and a3 != 0.0:
            for i in range(n):
                k = K[r, i]
                work5[i] += a5 * k
                work3[i] += a3 * k
        elif a5 != 0.0:
            for i in range(n):
                work5[i] += a5 * K[r, i]
        elif a3 != 0.0:
            for i in range(n):
                work3[i] += a3 * K[r, i]
    for i in range(n):
        sc = atol[i] + rtol[i] * max(abs(y[i]), abs(y_new[i]))
        scale[i] = sc
        work5[i] = work5[i] / sc
    if not dop:
        s5 = 0.0
        for i in range(n):
            s5 += work5[i] * work5[i]
        return abs(h) * np.sqrt(s5 / n)
    for i in range(n):
        work3[i] = work3[i] / scale[i]
    s5 = 0.0
    s3 = 0.0
    for i in range(n):
        s5 += work5[i] * work5[i]
        s3 += work3[i] * work3[i]
    if s5 == 0.0 and s3 == 0.0:
        return 0.0
    return abs(h) * s5 / np.sqrt((s5 + 0.01 * s3) * n)


@njit(cache=True)
def worst_component(work5):
    """Index of the largest scaled error of the last ``error_norm`` (a NaN wins)."""
    worst = 0
    worst_val = -1.0
    for i in range(work5.shape[0]):
        e5 = work5[i]
        if abs(e5) > worst_val or e5 != e5:
            worst_val = abs(e5) if e5 == e5 else np.inf
            worst = i
    return worst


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
                    types.float64, types.float64), cache=True, nogil=True)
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
@njit(cache=True)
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


# ------------------------------------------------------------------ the driver's pieces
# called from ``solve`` only, compiled into it as rk_step is
@njit(cache=True)
def _workspace(n_rows, f):
    """The arrays of one ``solve`` call: the stages K (K[0] = f), y_new, tmp, scale, work5, work3
    and the dense output's coefficients F."""
    n = f.shape[0]
    K = np.empty((n_rows, n))
    y_new = np.empty(n)
    tmp = np.empty(n)
    scale = np.empty(n)
    work5 = np.empty(n)
    work3 = np.empty(n)
    F = np.empty((7, n))
    for i in range(n):
        K[0, i] = f[i]
    return K, y_new, tmp, scale, work5, work3, F


@njit(cache=True)
def write_samples(rhs, p, method, t, h, t_new, y, y_new, K, A, C, P, F, tmp, sample_times, i_sample,
                  out, counters):
    """Write the samples sample_times[i_sample:] that fall in (t, t_new] of the step just accepted
    (dense output, its extra RHS calls counted in counters[2]); returns the next i_sample."""
    n_samples = sample_times.shape[0]
    if i_sample < n_samples and sample_times[i_sample] <= t_new:
        counters[2] += dense_prepare(rhs, p, method, t, h, y, y_new, K, A, C, P, F, tmp)
        while i_sample < n_samples and sample_times[i_sample] <= t_new:
            x = (sample_times[i_sample] - t) / h
            dense_eval(method, x, h, y, F, out[i_sample])
            i_sample += 1
    return i_sample


@njit(cache=True)
def _advance(y, y_new, K, f, n_stages):
    """Take the accepted step: y = y_new, and f = K[0] = its FSAL stage f(t_new, y_new)."""
    for i in range(y.shape[0]):
        y[i] = y_new[i]
        K[0, i] = K[n_stages, i]
        f[i] = K[n_stages, i]


@njit(cache=True)
def collapsed(t, h_floor, window, counters, watch):
    """Whether the step has collapsed: over the last ``window`` step attempts (since ``watch`` =
    [t, attempts] at the window's start) t advanced less than window x h_floor.  Starts the next
    window in ``watch`` when a window is complete and has not collapsed."""
    attempts = counters[0] + counters[1]
    if attempts - watch[1] >= window:
        if t - watch[0] < (attempts - watch[1]) * h_floor:
            return True
        watch[0], watch[1] = t, attempts
    return False


# ------------------------------------------------------------------ the driver
@njit(types.Tuple((types.int64, types.float64, types.float64, types.int64))(
    RHS_TYPE, _f8v, types.int64, types.float64, types.float64, _f8v, _f8v, types.float64,
    _f8m, _f8v, _f8v, _f8v, _f8v, _f8m, types.int64, types.int64, _f8v, _f8v, types.float64,
    types.int64, types.Array(types.int64, 1, "C"), _f8v, _f8v, types.int64, _f8m,
    types.float64, types.int64, types.int64, _f8v), cache=True, nogil=True)
def solve(rhs, p, method, t, t_end, y, f, h, A, B, C, E, E3, P, n_stages, error_order,
          atol, rtol, hmax, max_steps, counters, info, sample_times, i_sample, out,
          h_floor, window, pause_rhs, watch):
    """Advance (t, y) to t_end in place; f = f(t, y) on entry and exit.

    Fixed steps of h for RK4, adaptive otherwise.  Samples sample_times[i_sample:] that fall in
    (t_old, t_new] of an accepted step are written to out[i].  counters = [accepted, rejected,
    rhs calls] are updated; info = [t, h, component] describes a failure.

    Returns to the caller after an accepted step once ``pause_rhs`` > 0 RHS calls were made in
    this call (STATUS_PAUSED: call again with what it returned to go on, to the same bits).  An
    adaptive run whose progress over ``window`` step attempts is below ``window * h_floor`` has
    collapsed (STATUS_COLLAPSE; h_floor = 0 never); ``watch`` = [t, attempts] at the start of the
    current window, carried from call to call (initialise it to [t0, 0]).
    Returns (status, t, h_next, i_sample).
    """
    n = y.shape[0]
    K, y_new, tmp, scale, work5, work3, F = _workspace(A.shape[0], f)
    adaptive = method != RK4
    exponent = -1.0 / (error_order + 1) if adaptive else 0.0
    n_weights = E.shape[0]
    have_err = False  # work5 holds the scaled error of an attempt of this call
    watch_collapse = adaptive and h_floor > 0.0 and window > 0
    rhs_start = counters[2]
    h_next = h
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
                info[0], info[1] = t, h_step
                info[2] = worst_component(work5) if have_err else -1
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
            err = error_norm(K, E, E3, h_step, y, y_new, atol, rtol, scale, n_weights, work5, work3)
            have_err = True
            nonfinite = not np.isfinite(err)
            factor, accept = controller(err, exponent, rejected)
            if accept:
                h_next = h_step * factor
                if h_step < h_prop:  # clipped at t_end: keep the controller's step
                    h_next = max(h_next, h_prop)
                break
            counters[1] += 1
            rejected = True
            info[2] = worst_component(work5)
            h_prop = h_step * factor
            if counters[0] + counters[1] >= max_steps:
                info[0], info[1] = t, h_step
                return STATUS_BUDGET, t, h_step, i_sample
        t_new = t + h_step if h_step < t_end - t else t_end
        counters[0] += 1
        i_sample = write_samples(rhs, p, method, t, h_step, t_new, y, y_new, K, A, C, P, F, tmp,
                                 sample_times, i_sample, out, counters)
        _advance(y, y_new, K, f, n_stages)
        t = t_new
        if adaptive:
            h = h_next
        if watch_collapse and collapsed(t, h_floor, window, counters, watch):
            info[0], info[1], info[2] = t, h_step, worst_component(work5)
            return STATUS_COLLAPSE, t, h, i_sample
        if pause_rhs > 0 and counters[2] - rhs_start >= pause_rhs and t < t_end:
            return STATUS_PAUSED, t, h, i_sample
    return STATUS_OK, t, h, i_sample


def fastest_rate(rhs, p: np.ndarray, t: float, y: np.ndarray, typical: np.ndarray,
                 relative: np.ndarray) -> float:
    """|lambda|_max of the frozen-time Jacobian df/dy at (t, y); its inverse is the model's fastest
    time scale.  Central differences with steps max(1e-6 |y_i|, typical_i), typical_i alone where
    ``relative`` is False (phases, whose size means nothing), as ``bearstudy.modes``.  NaN if a
    step vanishes or the Jacobian is not finite."""
    y = np.asarray(y, dtype=float)
    steps = np.where(relative, np.maximum(1e-6 * np.abs(y), typical), typical)
    J = np.empty((y.size, y.size))
    fp, fm = np.empty_like(y), np.empty_like(y)
    for i in range(y.size):
        yp, ym = y.copy(), y.copy()
        yp[i] += steps[i]
        ym[i] -= steps[i]
        if not yp[i] > ym[i]:
            return float("nan")
        rhs(t, yp, p, fp)
        rhs(t, ym, p, fm)
        J[:, i] = (fp - fm) / (yp[i] - ym[i])
    if not np.all(np.isfinite(J)):
        return float("nan")
    return float(np.max(np.abs(np.linalg.eigvals(J))))


def collapse_floor(rhs, p: np.ndarray, t: float, y: np.ndarray, typical: np.ndarray,
                   relative: np.ndarray) -> float:
    """h_floor for ``solve``: ``COLLAPSE_FRACTION`` / |lambda|_max at (t, y) (``fastest_rate``);
    0 (no collapse check) where the Jacobian cannot be formed."""
    rate = fastest_rate(rhs, p, t, y, typical, relative)
    if not np.isfinite(rate) or rate <= 0.0:
        return 0.0
    return COLLAPSE_FRACTION / rate
