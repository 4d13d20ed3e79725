"""The libm-free functions of ``bearstudy.elementary`` (issue 23) against 80-bit long double."""

import numpy as np
from numba import njit

from bearstudy import elementary as E


@njit
def _apply(x, out, which):
    for i in range(x.size):
        if which == 0:
            out[i] = E.root9(x[i])
        elif which == 1:
            out[i] = E.pow109(x[i])
        elif which == 2:
            out[i] = E.sincos(x[i])[0]
        elif which == 3:
            out[i] = E.sincos(x[i])[1]
        else:
            out[i] = E.sqrt(x[i])


def _ulps(approx, exact):
    exact_d = exact.astype(np.float64)
    return np.abs((approx.astype(np.longdouble) - exact) / np.spacing(np.abs(exact_d)))


def _run(x, which):
    out = np.empty_like(x)
    _apply(x, out, which)
    return out


def test_root9_and_pow109_within_two_ulp_over_the_doubles():
    x = 10.0 ** np.random.default_rng(1).uniform(-270, 270, 20000)  # x^(10/9) stays finite and normal
    ld = x.astype(np.longdouble)
    root = ld ** (np.longdouble(1) / 9)
    assert _ulps(_run(x, 0), root).max() <= 1.1
    assert _ulps(_run(x, 1), ld * root).max() <= 2.0
    assert np.isclose(E.root9(5e-324), 5e-324 ** (1 / 9), rtol=1e-15)  # subnormal
    assert E.pow109(np.inf) == np.inf


def test_sincos_within_two_ulp_and_sqrt_exact():
    x = np.random.default_rng(2).uniform(-1000, 1000, 20000)
    ld = x.astype(np.longdouble)
    assert _ulps(_run(x, 2), np.sin(ld)).max() <= 2.0
    assert _ulps(_run(x, 3), np.cos(ld)).max() <= 2.0
    y = np.abs(x)
    assert np.array_equal(_run(y, 4), np.sqrt(y))


def test_the_plain_roller_loop_is_vectorised_with_fused_multiply_adds():
    """The lever of issue 23 that a small edit loses without a test failing elsewhere (a branch
    in a law, a libm call, an int/float conversion in the loop): the plain bearing's roller loop
    compiles to packed float64 code, the polynomials of root9 and sincos to packed FMAs."""
    import re

    import pytest
    from llvmlite import binding

    from bearstudy import Params
    from bearstudy import kernels as K

    features = binding.get_host_cpu_features()
    if not (features.get("avx2") and features.get("fma")):
        pytest.skip("the host has no AVX2 and FMA: LLVM does not vectorise the loop the same way")

    @njit(error_model="numpy")
    def plain(t, y, p, dydt):  # the undamped plain loop of kernels.rhs, inlined here to be read
        K._rhs(t, y, p, dydt, False, False, False)

    p = Params().to_array()
    y = np.zeros(2 * int(p[K.P_NQ]))
    plain(0.0, y, p, np.empty_like(y))
    ir = next(iter(plain.inspect_llvm().values()))
    packed_fma = re.findall(r"call <(\d+) x double> @llvm\.fma\.v\d+f64", ir)
    # root9's Horner steps (5) and Halley's denominator, sin's (6) and cos's (6) Horner steps,
    # the reduction (3): per contact and angle, in the vector body
    assert len(packed_fma) >= 2 * 6 + 6 + 6 + 3 and {int(n) for n in packed_fma} >= {4}
