"""Contact laws: small jitted functions that the RHS (``kernels.rhs``) assembles, each tested alone.

| law | function | source |
|---|---|---|
| Hertz line contact, Eq 16, Eq 17, Eq 22 and Eq 23 | ``hertz`` | the paper (exponent 10/9) |
| raceway traction, Eq 13, Eq 15, Eq 19 and Eq 21 | ``traction`` | the paper; sign: docs/model.md (c) |
| cage pocket, Eq 8, Eq 9, Eq 11 and Eq 12 | ``pocket`` | the paper |
| raceway contact damping | ``damped_hertz`` | beyond the paper: docs/model.md, contact damping |
| cage pocket damping | ``pocket`` (``zeta``) | beyond the paper: docs/model.md, contact damping |
| local defect (spall) | ``defect_drop`` | beyond the paper: docs/model.md, defects |
| pocket clearance | ``dead_band`` | beyond the paper: docs/model.md, cage body |
| cage-land contact | ``land`` | beyond the paper: docs/model.md, cage body |

A law added here must leave the paper's variants unchanged with its default (off) value:
``tests/test_reference.py`` compares the paper and consistent variants with stored runs.
"""

from __future__ import annotations

import math

from numba import njit

from . import jitcache  # noqa: F401  (Numba's cache directory, before any cached function)
from .elementary import pow109, root9, sqrt

EXP = 10.0 / 9.0  # Hertz line-contact load exponent, Eq 16 and Eq 22


@njit(cache=True, inline="always")
def hertz(k, gap):
    """Eq 16, Eq 17 / Eq 22, Eq 23: P = k Gamma^(10/9) H(Gamma).

    Gamma^(10/9) by ``elementary.pow109`` (no libm ``pow``, so that the roller loop vectorises:
    ``kernels.rhs``; within 2 ulp of the exact power)."""
    g = gap if gap > 0.0 else 1.0  # any positive value: the result is 0 below
    force = k * pow109(g)  # computed on both sides of the select: no branch in the roller loop
    return force if gap > 0.0 else 0.0


@njit(cache=True, inline="always")
def damped_hertz(k, gap, rate, zeta, mass):
    """Hertz contact (Eq 16, Eq 17 / Eq 22, Eq 23) with a viscous term that never pulls.

    P = max(0, k Gamma^(10/9) + c Gamma_dot) for Gamma > 0, else 0, with
    c = 2 zeta sqrt(k_t m) and k_t = dP/dGamma = (10/9) k Gamma^(1/9), the local tangent stiffness.
    Linearised about any compressed state, a mass m on this contact is a damped oscillator of
    damping ratio exactly zeta (so the log decrement is 2 pi zeta / sqrt(1 - zeta^2)); c vanishes
    with the deflection, so the force is continuous at first touch (the point of Hunt & Crossley,
    1975, J. Appl. Mech. 42, 440) and the contact releases without adhesion.  zeta = 0 gives
    ``hertz`` exactly.  Written with selects, not branches, so that the roller loop vectorises;
    Gamma^(1/9) by ``elementary.root9`` (as in ``hertz``), shared by the force and the stiffness.
    """
    g = gap if gap > 0.0 else 1.0  # any positive value: the result is 0 below
    root = root9(g)
    elastic = k * (g * root)  # = k pow109(g), as in ``hertz``
    # c = 2 zeta sqrt(k_t m) = [2 zeta sqrt((10/9) k m)] sqrt(Gamma^(1/9)): the bracket is
    # loop-invariant in the RHS
    c = (2.0 * zeta * sqrt(EXP * k * mass)) * sqrt(root)
    total = elastic + c * rate
    total = total if total > 0.0 else 0.0
    total = elastic if zeta == 0.0 else total
    return total if gap > 0.0 else 0.0


@njit(cache=True, inline="always")
def traction(dv, P, mu_max, v_sat, fsign):
    """Raceway traction force on the roller along the slip direction.

    Eq 13 / Eq 19 with the coefficient of Eq 15 / Eq 21: mu = mu_max |dv|/v_sat below v_sat (the
    paper's 0.04 |dv| with 0.002 and 0.05), mu_max above.  ``fsign`` = +1 drives the slip to zero
    (docs/model.md (c)); -1 is the sign as printed.
    """
    adv = abs(dv)
    # Eq 15, Eq 21; the slope mu_max / v_sat is loop-invariant in the RHS (one division per call)
    mu = (mu_max / v_sat) * adv if adv < v_sat else mu_max
    force = fsign * mu * P
    force = -force if dv < 0.0 else force  # selects, not branches: the roller loop vectorises
    return force if dv != 0.0 else 0.0


@njit(cache=True, inline="always")
def pocket(k_c, r_m, rel, rel_rate, zeta, mass):
    """Front and rear cage pocket forces (P_fc, P_rc), Eq 8, Eq 9, Eq 11 and Eq 12, for a roller at angle
    ``rel`` from its pocket centre (the paper's pocket has no clearance).

    With ``zeta`` > 0 a viscous term c r_m rel_rate, c = 2 zeta sqrt(k_c m), m the roller-cage
    reduced mass, acts in the closed side of the pocket, and never pulls.  Written with selects,
    not branches, so that the roller loop vectorises."""
    P = k_c * r_m * rel  # Eq 8 (rel > 0); Eq 11 is -P (rel < 0)
    damp = 2.0 * zeta * sqrt(k_c * mass) * r_m * rel_rate
    P = P + damp if zeta != 0.0 else P
    front = P if P > 0.0 else 0.0
    rear = -P if P < 0.0 else 0.0
    return (front if rel > 0.0 else 0.0), (rear if rel < 0.0 else 0.0)


@njit(cache=True, inline="always")
def wrap(angle):
    """``angle`` mapped to [-pi, pi)."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))


@njit(cache=True, inline="always")
def defect_drop(x, half_width, depth, radius):
    """Loss of contact deflection [m] where the contact lies at arc distance ``x`` from the centre
    of a rectangular defect of half-width a and depth h.

    The roller does not reach the defect's bottom when the defect is narrow: a circle of radius R
    (the relative radius of curvature of the two surfaces) spanning the defect can sink only until
    it meets the nearer edge, at horizontal distance a - |x| from the contact: by
    R - sqrt(R^2 - (a - |x|)^2).  So drop(x) = min(h, R - sqrt(R^2 - (a - |x|)^2)) for |x| < a,
    0 outside.  This is the curvature limit of the spall model of Sawalhi & Randall (2008, MSSP
    22(8), 1924-1951), written as the exact circle (their paths are built from the same geometry);
    it rises from zero with zero slope at each edge (drop ~ u^2 / 2R), so the force has no jump.
    """
    u = half_width - abs(x)
    if u <= 0.0:
        return 0.0
    if u >= radius:
        return depth
    sag = radius - math.sqrt(radius * radius - u * u)
    return sag if sag < depth else depth


@njit(cache=True, inline="always")
def dead_band(x, half):
    """``x`` less a free play of +-``half`` (0 inside it): a pocket with a clearance."""
    if x > half:
        return x - half
    if x < -half:
        return x + half
    return 0.0


@njit(cache=True, inline="always")
def land(k, gap, rate, zeta, mass, mu, slip, v_sat):
    """Cage-land contact: (normal force N, friction force F on the cage along the slip axis).

    N: the damped Hertz line-contact law of the raceways (``damped_hertz``: exponent 10/9, a
    viscous term that vanishes with the deflection and never pulls), the dry-contact form of the
    cage-race interaction of Ghaisas, Wassgren & Sadeghi (2004, J. Tribol. 126, 469-477).  F:
    Coulomb friction -mu N sign(slip), regularised linearly below the slip speed v_sat as Eq 15
    and Eq 21 regularise the raceway traction, so that it is continuous at zero slip."""
    N = damped_hertz(k, gap, rate, zeta, mass)
    a = abs(slip)
    mu_eff = mu * a / v_sat if a < v_sat else mu
    if slip > 0.0:
        return N, -mu_eff * N
    if slip < 0.0:
        return N, mu_eff * N
    return N, 0.0
# ------------------------------------------------------------------ lubricated contacts
# docs/model.md, "Lubricated contacts".  Each law below is tested alone in
# tests/test_lubricated.py against its published form; the kernel calls them only when
# lubrication = 'ehl' (P_LUB), so the dry variants are untouched.

#: Pan & Hamrock (1989), J. Tribol. 111, 246-251, line contact: H = c W'^a U^b G^g
PH_CENTRAL = (2.922, -0.166, 0.692, 0.470)
PH_MINIMUM = (1.714, -0.128, 0.694, 0.568)


@njit(cache=True, inline="always")
def film_line(u, w, R, E, eta0, alpha, c, a_w, b_u, g_g):
    """Isothermal EHL film thickness [m] of a line contact by Pan & Hamrock (1989):
    h / R = c W'^a_w U^b_u G^g_g, W' = w / (E' R), U = eta0 u / (E' R), G = alpha E',
    with w the load per unit length [N/m], u the mean entrainment speed (u_1 + u_2)/2 [m/s],
    R the reduced radius and E' = 2 / ((1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2).  Central film:
    (c, a, b, g) = PH_CENTRAL, minimum film: PH_MINIMUM.  0 for u <= 0 or w <= 0."""
    if u <= 0.0 or w <= 0.0:
        return 0.0
    W = w / (E * R)
    U = eta0 * u / (E * R)
    return R * c * math.exp(a_w * math.log(W) + b_u * math.log(U) + g_g * math.log(alpha * E))


@njit(cache=True, inline="always")
def thermal_factor(L, ph_over_E, srr):
    """Inlet shear heating reduction of the isothermal film, Gupta, Cheng, Zhu, Forster, Schrand
    (1992), Tribol. Trans. 35, 269-274:
    phi_T = (1 - 13.2 (p_h/E') L^0.42) / (1 + 0.213 (1 + 2.23 SRR^0.83) L^0.64),
    L = beta eta0 u^2 / k_f the thermal loading (beta = -d ln eta / dT, k_f the oil's
    conductivity), SRR = |slide| / u.  Kept in [0.05, 1] (the fit's range ends near 0.1)."""
    if L <= 0.0:
        return 1.0
    srr_term = 1.0 + 2.23 * srr**0.83 if srr > 0.0 else 1.0
    return thermal_factor_ln(math.log(L), ph_over_E, srr_term)


@njit(cache=True, inline="always")
def thermal_factor_ln(ln_L, ph_over_E, srr_term):
    """``thermal_factor`` from ln L and the sliding term 1 + 2.23 SRR^0.83: both powers of L from
    one logarithm (exp(0.42 ln L), exp(0.64 ln L): two exponentials instead of two ``pow``, the
    same value to rounding; the kernel's hot path, docs/reproduction.md, lubricated cost)."""
    phi = ((1.0 - 13.2 * ph_over_E * math.exp(0.42 * ln_L))
           / (1.0 + 0.213 * srr_term * math.exp(0.64 * ln_L)))
    if phi < 0.05:
        return 0.05
    return phi if phi < 1.0 else 1.0


@njit(cache=True, inline="always")
def tanh(z):
    """tanh z from one ``expm1`` (tanh |z| = -m / (2 + m), m = expm1(-2 |z|)): the same value as
    math.tanh to rounding, exact near 0 (no cancellation), about half libm's tanh's cost."""
    m = math.expm1(-2.0 * abs(z))
    t = -m / (2.0 + m)
    return t if z >= 0.0 else -t


@njit(cache=True, inline="always")
def ehl_traction(dv, P, u, half_c, l, film_c, E, eta0, alpha, therm_c, lam, shear_modulus,
                 cap_c, fsign):
    """EHL traction force [N] on the roller along the slip direction of a line contact carrying
    P [N] at entrainment speed u [m/s] and slip dv [m/s] (replaces Eq 15 / Eq 21).

    mu = lam tanh(S dv / lam): the limiting shear stress tau_L = lam p of Bair & Winer (1979,
    J. Lubr. Technol. 101, 258-265) reached smoothly (tanh: odd, C-infinity through zero slip,
    the same initial slope and limit as Bair & Winer's 1 - exp(-x)), with the zero-slip slope S
    [s/m] of Johnson & Tevaarwerk's (1977, Proc. R. Soc. A 356, 215-236) Maxwell fluid in its
    linear regime: viscous and elastic compliances in series,
        1/S = h p / eta_p  +  h u p / (G a)  +  P / cap_c,
    h the central film (Pan & Hamrock x Gupta's thermal factor at SRR = 0), a the Hertz
    half-width a = half_c sqrt(P), p = P / (2 a l) the mean pressure, eta_p = eta0 exp(alpha p)
    (Barus; exponent capped at 40, where the elastic term rules), G the oil's shear modulus.
    The third term is a numerical compliance: it keeps the roller's spin relaxation time
    m / (2 S P) >= tau_min (cap_c = m / (2 tau_min)), so that the traction's stiffness at zero
    slip cannot collapse the explicit integrator's step (cap_c = 0: no such term)."""
    if P <= 0.0:
        return 0.0
    sq = math.sqrt(P)
    a = half_c * sq
    p_mean = P / (2.0 * a * l)
    h = film_c * math.exp(PH_CENTRAL[2] * math.log(u) + PH_CENTRAL[1] * math.log(P)) if u > 0.0 else 0.0
    if h > 0.0 and therm_c > 0.0:  # at SRR = 0: the sliding term is 1
        h *= thermal_factor_ln(math.log(therm_c * u * u), 4.0 / math.pi * p_mean / E, 1.0)
    x = alpha * p_mean
    eta_p = eta0 * math.exp(x if x < 40.0 else 40.0)
    compliance = h * p_mean / eta_p + h * u * p_mean / (shear_modulus * a)
    if cap_c > 0.0:
        compliance += P / cap_c
    if compliance <= 0.0 or lam <= 0.0:
        return 0.0
    mu = lam * tanh(dv / (compliance * lam))
    return fsign * mu * P


@njit(cache=True, inline="always")
def rolling_resistance(u, P, rr_c):
    """Hydrodynamic rolling force [N] of a lubricated line contact, the Goksem & Hargreaves
    (1978) form as Harris & Kotzalas give it (vol 2): F_R = 2.86 E' R l G^0.022 U^0.66 W^0.47,
    U = eta0 u/(E' R), W = P/(E' R l); written F_R = rr_c u^0.66 P^0.47 with the constant part
    rr_c from ``Params.to_array``.  0 for u <= 0 or P <= 0."""
    if u <= 0.0 or P <= 0.0:
        return 0.0
    return rr_c * math.exp(0.66 * math.log(u) + 0.47 * math.log(P))


@njit(cache=True, inline="always")
def roller_drag(v, drag_c):
    """Drag [N] of a roller moving at v [m/s] through the oil-air mixture, against v:
    F_D = C_D rho_mix D l v |v| / 2 (Harris & Kotzalas vol 2); drag_c = C_D rho_mix D l / 2."""
    return drag_c * v * abs(v)


@njit(cache=True, inline="always")
def cage_drag(omega_c, cage_c):
    """Couette (Petroff) moment [N m] of the cage's guiding land turning at omega_c in the
    oil-air mixture: M = 2 pi eta_mix r^3 b omega_c / c_land; cage_c = 2 pi eta_mix r^3 b / c_land."""
    return cage_c * omega_c


#: The eccentricity ratio at which the land film's forces stop growing (docs/model.md, lubricated
#: contacts: the film near eps = 1 is left to the dry land contact of ``land``).
LAND_FILM_EPS_MAX = 0.95


@njit(cache=True, inline="always")
def short_bearing(eps, eps_dot, omega, film_c, clearance, squeeze_cap):
    """Film force of a short journal bearing (Ocvirk 1952, NACA TN 2808: the axial pressure flow
    only, L/D small) with the half-Sommerfeld (pi-film) condition, the forms of Childs (1993,
    *Turbomachinery Rotordynamics*, ch. 3) and Hamrock, Schmid & Jacobson (2004, ch. 10):

        f_n = -K [ eps^2 |w| / (1 - eps^2)^2 + pi eps_dot (1 + 2 eps^2) / (2 (1 - eps^2)^(5/2)) ]
        f_t =  K sgn(w) [ pi eps |w| / (4 (1 - eps^2)^(3/2)) + 2 eps eps_dot / (1 - eps^2)^2 ]

    on the journal, along the eccentricity (from the bush's centre to the journal's) and along its
    +90 degree turn (the tangential squeeze term times cos(delta) = a / sqrt(a^2 + eps_dot^2),
    a = eps |w| / 2, the shift delta of the positive half from (0, pi): +-1 where the rotation
    rules, 0 for a pure squeeze, so that f_t stays continuous where w changes sign, as the
    half-Sommerfeld film does); K = film_c = mu R L^3 / c^2, w = omega_journal + omega_bush - 2 phi_dot
    the film's effective speed (phi the line of centres' angle), eps_dot = de/dt / c.  The
    positive-pressure half follows the sign of w (for w < 0 the mirror image).  Steady: the load
    W = (K |w| / 4) eps sqrt(16 eps^2 + pi^2 (1 - eps^2)) / (1 - eps^2)^2 at the attitude angle
    tan(phi) = pi sqrt(1 - eps^2) / (4 eps).  eps is evaluated at most at LAND_FILM_EPS_MAX;
    the squeeze terms' damping coefficient (on de/dt) is capped at ``squeeze_cap`` [N s/m]
    (0: no cap).  Returns (f_n, f_t) [N]."""
    e = eps if eps < LAND_FILM_EPS_MAX else LAND_FILM_EPS_MAX
    q = 1.0 - e * e
    sq = math.sqrt(q)
    w = abs(omega)
    sgn = 1.0 if omega >= 0.0 else -1.0
    scale = 1.0
    if squeeze_cap > 0.0:
        d = film_c * math.pi * (1.0 + 2.0 * e * e) / (2.0 * clearance * q * q * sq)
        if d > squeeze_cap:
            scale = squeeze_cap / d
    sd = scale * eps_dot
    f_n = -film_c * (e * e * w / (q * q) + math.pi * sd * (1.0 + 2.0 * e * e) / (2.0 * q * q * sq))
    # the squeeze term's tangential part turns with the positive half: +-1 where the rotation
    # rules, 0 for a pure squeeze (the half (pi/2, 3 pi/2), symmetric): cos of the half's shift
    a = 0.5 * e * w
    turn = a / math.sqrt(a * a + eps_dot * eps_dot) if a != 0.0 else 0.0
    f_t = film_c * (sgn * math.pi * e * w / (4.0 * q * sq) + sgn * turn * 2.0 * e * sd / (q * q))
    return f_n, f_t


@njit(cache=True, inline="always")
def land_couette(eps, omega_rel, couette_c):
    """Couette (Petroff) moment [N m] of an eccentric full film on the member turning at omega_rel
    relative to the other: M = 2 pi mu R^3 L omega_rel / (c sqrt(1 - eps^2)) (the shear stress
    mu R omega_rel / h integrated over h = c (1 + eps cos theta); Hamrock, Schmid & Jacobson ch.
    10, the journal's friction torque less its pressure part), against omega_rel;
    couette_c = 2 pi mu R^3 L / c; eps at most LAND_FILM_EPS_MAX."""
    e = eps if eps < LAND_FILM_EPS_MAX else LAND_FILM_EPS_MAX
    return -couette_c * omega_rel / math.sqrt(1.0 - e * e)
