"""Elementary functions for the RHS, written so that LLVM can vectorise the roller loop (issue 23).

The RHS spends most of its time in 13 x 2 calls of libm's ``pow`` (the Hertz exponent 10/9,
Eq 16, Eq 22) and 13 x 2 of ``sin``/``cos`` (Eq 5's angle beta_j).  A call into libm stops LLVM
from vectorising the loop over the rollers, and ``pow`` is a general function paying for
generality the model does not need.  The functions here use only +, -, *, /, floor, selects and
bit operations on the float64 representation, inline, so that the loop over the rollers compiles
to AVX2 code (4 rollers per instruction) without any vector math library (SVML is not needed).
``root9``, ``pow109`` and ``sincos`` are emitted as LLVM IR in place (Numba intrinsics built by
``_root9_ir`` and ``_sincos_ir``), not as Numba functions that Numba's front end inlines at each
call: the RHS compiles in 0.7x the time.  Their Horner steps, the reduction's and Halley's
denominator are fused multiply-adds (``llvm.fma``: one rounding, half the latency of a multiply
and an add; the same bits on any machine, since the operation is IEEE's correctly rounded one).
That took the RHS from 0.349 to 0.322 of the old kernel's cost (docs/reproduction.md, "RHS
cost"); the accuracy is that of the unfused form (root9 and pow109: the same error statistics
on 2e5 inputs; sin/cos: at most 1.40 ulp, where the unfused form had 1.47).

| function | what | accuracy (``tests/test_elementary.py``, against 80-bit long double) |
|---|---|---|
| ``root9(x)`` | x^(1/9), x > 0 | <= 1 ulp |
| ``pow109(x)`` | x^(10/9) = x root9(x), x > 0 | <= 2 ulp |
| ``sincos(x)`` | (sin x, cos x), for |x| < 1.6e6 rad | <= 2 ulp (absolute 2^-53 near zeros) |

Sources (methods and published coefficients; no code taken over):

* ``root9``: the exponent split x = 2^(9q + r) m, m in [1, 2), gives x^(1/9) = 2^q (2^r m)^(1/9);
  a degree-5 Chebyshev fit of m^(1/9) on [1, 2] (relative error 8.8e-7, fitted by
  ``numpy.polynomial.chebyshev`` and written below) times 2^(r/9) is the start of one step of
  Halley's method for y^9 = u, y <- y + y (u - y^9) / (5 y^9 + 4 u), whose error is cubic in the
  start's (a few 1e-18), so the result carries only the rounding of the last operations.
* ``sincos``: Cody & Waite's reduction x = n pi/2 + r, |r| <= pi/4, with pi/2 split in three
  parts of which the first two have 33 significant bits, so that n * part is exact for
  |n| < 2^20 (the constants PIO2_1, PIO2_2, PIO2_2T of fdlibm's ``e_rem_pio2.c``, Sun
  Microsystems 1993, also in musl); sin and cos of r by the minimax polynomials of fdlibm's
  ``k_sin.c`` and ``k_cos.c`` (coefficients S1-S6 and C1-C6, error below 2^-58 on |r| <= pi/4),
  and the quadrant chosen by selects, not by a branch.  Past |x| = 1.6e6 rad (3.4 hours of
  simulated cage revolution at 3000 r/min) n * PIO2_1 is rounded and the error grows like
  |x| 2^-53, the error that the angle itself already carries there.

These are not bit-identical to glibc's ``pow``, ``sin`` and ``cos`` (which differ by up to 1 ulp
from the exact value themselves); note also that ``gap**(10.0/9.0)`` computes the power of the
double nearest 10/9 (which is 5e-17 above it: 3 ulp at gap = 1 um), ``pow109`` the power 10/9.
docs/reproduction.md ("RHS cost") shows what this moves in a run.
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from . import jitcache  # noqa: F401  (Numba's cache directory, before any cached function)


@intrinsic
def _bits(typingctx, x):
    """The IEEE-754 bit pattern of a float64, as an int64 (no conversion)."""
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose bit pattern is the int64 ``i``."""
    if not isinstance(i, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def sqrt(typingctx, x):
    """IEEE square root, correctly rounded like libm's ``sqrt`` (NaN below 0), as LLVM's
    ``llvm.sqrt`` intrinsic: Numba's ``math.sqrt`` calls libm, which stops the vectoriser."""
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.sqrt", [ir.DoubleType()])
        return builder.call(fn, args)

    return types.float64(types.float64), codegen


@intrinsic
def floor(typingctx, x):
    """floor(x) as a float64 (``llvm.floor``: one ``vroundpd`` for 4 lanes).  Numba's ``math.floor``
    returns an int64, and AVX2 has no packed float64 <-> int64 conversion, so each lane of a
    vectorised loop went through the scalar unit and back (issue 23).  Exact, like ``math.floor``."""
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.floor", [ir.DoubleType()])
        return builder.call(fn, args)

    return types.float64(types.float64), codegen


_TWO52 = 2.0**52
_TWO52_BITS = 0x4330000000000000


@njit(cache=True, inline="always")
def as_float(i):
    """float(i), exactly, for 0 <= i < 2^52, by integer and float adds that vectorise (the bits of
    2^52 + i, less 2^52): the roller index in the roller loop, without a scalar conversion."""
    return _from_bits(i | _TWO52_BITS) - _TWO52


_MANTISSA = 0x000FFFFFFFFFFFFF
_EXP_ONE = 1023
# x below 2^-900 is scaled by 2^(9 * 20) first (subnormal inputs have no implicit bit)
_TINY = 2.0**-900
_UP = 2.0**180
_DOWN = 2.0**-20
# m^(1/9) on [1, 2], degree-5 Chebyshev fit in (m - 1.5), max relative error 8.8e-7
_R0, _R1, _R2 = 1.046081179422825, 0.07748903264849076, -0.022906906126786163
_R3, _R4, _R5 = 0.009590638524172196, -0.005180992184131452, 0.002765179664963698


_F64 = ir.DoubleType()
_I64 = ir.IntType(64)


def _f(v):
    return ir.Constant(_F64, v)


def _i(v):
    return ir.Constant(_I64, v)


def _fma(builder, a, b, c):
    """a b + c, rounded once (``llvm.fma``: one vfmadd for 4 lanes; the same bits on every
    machine, also one without FMA, where LLVM calls libm's correctly rounded ``fma``)."""
    fn = builder.module.declare_intrinsic("llvm.fma", [_F64], ir.FunctionType(_F64, [_F64] * 3))
    return builder.call(fn, [a, b, c])


def _poly(builder, s, coefs):
    """c0 + s (c1 + s (c2 + ...)) by Horner's rule, innermost first, each step one fused
    multiply-add (one rounding instead of two, and half the latency of a mul and an add)."""
    acc = _f(coefs[-1])
    for c in reversed(coefs[:-1]):
        acc = _fma(builder, s, acc, _f(c))
    return acc


def _root9_of_2r(builder, r):
    """2^(r/9) for r = 0 .. 8, by binary powering of r's bits with selects (a table lookup would
    stop the vectoriser; one select per bit, not one per value).  It only starts Halley's step,
    so its rounding (<= 2 ulp) does not reach root9's result beyond the last operations'."""
    v = None
    for bit, c in ((1, 1.080059738892306), (2, 1.1665290395761165), (4, 1.360790000174377),
                   (8, 1.8517494245745807)):  # 2^(1/9), 2^(2/9), 2^(4/9), 2^(8/9)
        on = builder.icmp_signed("!=", builder.and_(r, _i(bit)), _i(0))
        factor = builder.select(on, _f(c), _f(1.0))
        v = factor if v is None else builder.fmul(v, factor)
    return v


def _root9_ir(builder, x):
    """The IR of x^(1/9) (module table): every operation in the order of the formula below."""
    tiny = builder.fcmp_ordered("<", x, _f(_TINY))
    xs = builder.select(tiny, builder.fmul(x, _f(_UP)), x)
    b = builder.bitcast(xs, _I64)
    e = builder.sub(builder.ashr(b, _i(52)), _i(_EXP_ONE))  # xs = 2^e m, m in [1, 2)
    # q = floor(e / 9): exact for 0 <= e + 1026 < 3640;  r = e - 9 q = 0 .. 8
    q = builder.sub(builder.ashr(builder.mul(builder.add(e, _i(9 * 114)), _i(7282)), _i(16)), _i(114))
    r = builder.sub(e, builder.mul(_i(9), q))
    frac = builder.and_(b, _i(_MANTISSA))
    m = builder.bitcast(builder.or_(frac, _i(_EXP_ONE << 52)), _F64)
    u = builder.bitcast(builder.or_(frac, builder.shl(builder.add(r, _i(_EXP_ONE)), _i(52))), _F64)  # 2^r m
    s = builder.fsub(m, _f(1.5))
    y = builder.fmul(_root9_of_2r(builder, r), _poly(builder, s, (_R0, _R1, _R2, _R3, _R4, _R5)))
    y2 = builder.fmul(y, y)
    y4 = builder.fmul(y2, y2)
    y9 = builder.fmul(builder.fmul(y4, y4), y)
    # Halley's step for y^9 = u: y + y (u - y^9) / (5 y^9 + 4 u)
    num = builder.fmul(y, builder.fsub(u, y9))
    den = _fma(builder, _f(5.0), y9, builder.fmul(_f(4.0), u))
    y = builder.fadd(y, builder.fdiv(num, den))
    scale = builder.bitcast(builder.shl(builder.add(q, _i(_EXP_ONE)), _i(52)), _F64)  # 2^q, exactly
    root = builder.fmul(y, scale)
    return builder.select(tiny, builder.fmul(root, _f(_DOWN)), root)


@intrinsic
def _root9(typingctx, x):
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, signature, args):
        return _root9_ir(builder, args[0])

    return types.float64(types.float64), codegen


@intrinsic
def _pow109(typingctx, x):
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, signature, args):
        return builder.fmul(args[0], _root9_ir(builder, args[0]))

    return types.float64(types.float64), codegen


# root9 and pow109 are LLVM IR emitted in place (intrinsics), not Numba functions inlined by
# Numba's front end: the same operations, compiled in a fraction of the time (docs/reproduction.md,
# "Compile time"); these one-line wrappers let Python call them too.
@njit(cache=True, inline="always")
def root9(x):
    """x^(1/9) for x > 0 (finite or inf), without ``pow``: see the module's table."""
    return _root9(x)


@njit(cache=True, inline="always")
def pow109(x):
    """x^(10/9) = x x^(1/9) for x > 0 (the Hertz line-contact exponent, Eq 16, Eq 22)."""
    return _pow109(x)


# Cody-Waite reduction by pi/2 (fdlibm e_rem_pio2.c): PIO2_1 and PIO2_2 have 33 bits
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_2T = 2.02226624879595063154e-21
# fdlibm k_sin.c: sin(r) = r + r^3 (S1 + r^2 S2 + ...), |r| <= pi/4
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
# fdlibm k_cos.c: cos(r) = 1 - r^2/2 + r^4 (C1 + r^2 C2 + ...), |r| <= pi/4
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


def _sincos_ir(builder, x):
    """The IR of (sin x, cos x) (module table), in the order of the formulas in the comments."""
    floor_fn = builder.module.declare_intrinsic("llvm.floor", [_F64])
    n = builder.call(floor_fn, [builder.fadd(builder.fmul(x, _f(_INV_PIO2)), _f(0.5))])
    # r = ((x - n PIO2_1) - n PIO2_2) - n PIO2_2T = x - n pi/2, |r| <= pi/4
    minus_n = builder.fneg(n)
    r = _fma(builder, minus_n, _f(_PIO2_1), x)  # n PIO2_1 is exact (33 bits): as x - n PIO2_1
    r = _fma(builder, minus_n, _f(_PIO2_2), r)
    r = _fma(builder, minus_n, _f(_PIO2_2T), r)
    z = builder.fmul(r, r)
    # sin r = r + (z r) (S1 + z (S2 + ...))
    sin_r = _fma(builder, builder.fmul(z, r), _poly(builder, z, (_S1, _S2, _S3, _S4, _S5, _S6)), r)
    # cos r = w + (((1 - w) - hz) + (z z) (C1 + z (C2 + ...))), hz = z / 2, w = 1 - hz
    hz = builder.fmul(_f(0.5), z)
    w = builder.fsub(_f(1.0), hz)
    tail = builder.fsub(builder.fsub(_f(1.0), w), hz)
    cos_r = builder.fadd(w, _fma(builder, builder.fmul(z, z),
                                 _poly(builder, z, (_C1, _C2, _C3, _C4, _C5, _C6)), tail))
    # the quadrant k = n - 4 floor(n / 4) = 0 .. 3, by selects
    k = builder.fsub(n, builder.fmul(_f(4.0), builder.call(floor_fn, [builder.fmul(_f(0.25), n)])))

    def eq(v):
        return builder.fcmp_ordered("==", k, _f(v))

    odd = builder.or_(eq(1.0), eq(3.0))
    a = builder.select(odd, cos_r, sin_r)
    c = builder.select(odd, sin_r, cos_r)
    sin_x = builder.select(builder.fcmp_ordered(">=", k, _f(2.0)), builder.fneg(a), a)
    cos_x = builder.select(builder.or_(eq(1.0), eq(2.0)), builder.fneg(c), c)
    return sin_x, cos_x


@intrinsic
def _sincos(typingctx, x):
    if not isinstance(x, types.Float):
        return None
    sig = types.UniTuple(types.float64, 2)(types.float64)

    def codegen(context, builder, signature, args):
        return context.make_tuple(builder, signature.return_type, _sincos_ir(builder, args[0]))

    return sig, codegen


@njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) without a call into libm: see the module's table."""
    return _sincos(x)
