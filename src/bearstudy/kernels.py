"""All hot kernels of the bearing-pedestal model (Eq 1 to Eq 29 of the paper), jitted with Numba.

Where each equation is (``grep "Eq 11"`` finds its code):

| equation | what | function |
|---|---|---|
| Eq 1 | roller spin | ``rhs`` |
| Eq 2 | roller revolution | ``rhs`` |
| Eq 3 | roller radial motion | ``rhs`` |
| Eq 4 | roller mass | ``params.Params.m`` |
| Eq 5 | roller angle beta_j | ``_roller`` |
| Eq 6 | centrifugal force | ``rhs`` |
| Eq 7, Eq 10 | cage pocket friction | ``rhs`` |
| Eq 8, Eq 9, Eq 11, Eq 12 | cage pocket forces | ``laws.pocket`` via ``_roller`` |
| Eq 13, Eq 15, Eq 19, Eq 21 | raceway traction | ``laws.traction`` via ``_roller`` |
| Eq 14, Eq 20 | sliding speeds | ``_roller`` |
| Eq 16, Eq 17, Eq 22, Eq 23 | Hertz contact forces | ``laws.hertz``, ``laws.damped_hertz`` |
| Eq 18, Eq 24 | contact deflections | ``_roller`` |
| Eq 25 | inner ring | ``rhs`` |
| Eq 26 | load | ``load_force`` |
| Eq 27 | cage | ``rhs`` |
| Eq 28 | outer ring and pedestal | ``rhs`` |
| Eq 29 | the whole system | ``rhs`` |
| Eq 30 to Eq 33 | slip rates, pure-rolling speeds | ``metrics``, ``params.Params`` |
| beyond the paper | EHL traction, rolling forces, drag | ``_ehl_tractions``, ``lubricated_drag`` |

State layout, for Z rollers (nq = 3 Z + 5 coordinates, then their nq velocities)::

    q[0:Z]      eta_j    roller spin angle [rad] (Eq 1)
    q[Z:2Z]     w_j      roller revolution angle from its own pocket [rad] (Eq 2, Eq 5, Eq 8, Eq 11)
    q[2Z:3Z]    d_j      roller radial displacement [m] (Eq 3)
    q[3Z+0..1]  x_i, y_i inner ring [m] (Eq 25)
    q[3Z+2]     phi_c    cage angle [rad] (Eq 27)
    q[3Z+3..4]  x_o, y_o outer ring and pedestal [m] (Eq 28)
    q[3Z+5..6]  x_c, y_c cage centre [m], only with the cage body on (docs/model.md, cage body)
    y = [q, dq/dt]

The layout, the parameter slots ``P_*`` and the force order are declared once in
``interface`` (BLOCKS, PARAMETERS, ROLLER_FORCES); the kernel reads nq from ``p[P_NQ]``.

Every kernel takes the flat parameter vector built by ``Params.to_array`` (indices ``P_*``).
The RHS signature ``rhs(t, y, p, dydt)`` is the one the integrators accept for any problem.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from . import jitcache  # noqa: F401  (Numba's cache directory, before any cached function)
from . import laws as L
from .elementary import as_float, sincos
from .integrators import RHS_SIG

# ---------------------------------------------------------------- parameter vector layout
# Declared once in interface.PARAMETERS (slot i is its row i); the names stay the kernel's.
from .interface import (  # noqa: F401  (the layout, from BLOCKS)
    N_BODY_OUTPUTS,
    N_PARAMS,
    N_ROLLER_FORCES,
    P_BETA_PAPER,
    P_C,
    P_CAGE_BODY,
    P_CAGE_CLEAR,
    P_CAGE_DRAG,
    P_CAGE_GUIDE,
    P_CAGE_MASS,
    P_CAGE_UNBAL,
    P_CAGE_X,
    P_DEFECT,
    P_DEFECT_ANGLE,
    P_DEFECT_DEPTH,
    P_DEFECT_HALF,
    P_DEFECT_R_IN,
    P_DEFECT_R_OUT,
    P_DEFECT_ROLLER,
    P_DRAG,
    P_EHL_ALPHA,
    P_EHL_CAP,
    P_EHL_E,
    P_EHL_ETA0,
    P_EHL_FILM_I,
    P_EHL_FILM_O,
    P_EHL_G,
    P_EHL_HALF_I,
    P_EHL_HALF_O,
    P_EHL_LAM,
    P_EHL_THERM,
    P_FA,
    P_FSIGN,
    P_G,
    P_GAP,
    P_IC,
    P_JR,
    P_K,
    P_KC,
    P_KI,
    P_KO,
    P_LAND_COUETTE,
    P_LAND_FILM,
    P_LAND_K,
    P_LAND_MU,
    P_LAND_R,
    P_LAND_SQUEEZE_CAP,
    P_LAND_ZETA,
    P_LEN,
    P_LOAD_SINE,
    P_LUB,
    P_M,
    P_M_POCKET,
    P_MIN,
    P_MOUT,
    P_MUC,
    P_MUMAX,
    P_NQ,
    P_OMEGA,
    P_OUTER_REL,
    P_POCKET_ABS,
    P_POCKET_HALF,
    P_RI,
    P_RING_G,
    P_RM,
    P_RO,
    P_RR,
    P_RR_I,
    P_RR_O,
    P_SLIP_ROLLER,
    P_UNBALANCE,
    P_VSAT,
    P_Z,
    P_ZETA,
    P_ZETA_POCKET,
    coords_of,
    layout,
    state_names,
)

DEFECT_OUTER, DEFECT_INNER, DEFECT_ROLLER = 1, 2, 3
GUIDE_ROLLER, GUIDE_OUTER, GUIDE_INNER = 1, 2, 3


@njit(cache=True, inline="always")
def _defect_drops(j, t, beta, y, p, Z):
    """Loss of deflection (inner, outer) of roller j over a local defect (docs/model.md, defects)."""
    kind = p[P_DEFECT]
    if kind == 0.0:
        return 0.0, 0.0
    half, depth = p[P_DEFECT_HALF], p[P_DEFECT_DEPTH]
    if kind == DEFECT_OUTER:  # fixed in space
        x = p[P_RO] * L.wrap(beta - p[P_DEFECT_ANGLE])
        return 0.0, L.defect_drop(x, half, depth, p[P_DEFECT_R_OUT])
    if kind == DEFECT_INNER:  # turns with the shaft
        x = p[P_RI] * L.wrap(beta - p[P_DEFECT_ANGLE] - p[P_OMEGA] * t)
        return L.defect_drop(x, half, depth, p[P_DEFECT_R_IN]), 0.0
    if j != int(p[P_DEFECT_ROLLER]):
        return 0.0, 0.0
    # a spot on roller j at angle defect_angle + eta_j from its outward radius: it meets the
    # outer race at 0 and the inner race at pi (mod 2 pi)
    psi = p[P_DEFECT_ANGLE] + y[j]
    drop_i = L.defect_drop(p[P_RR] * L.wrap(psi - math.pi), half, depth, p[P_DEFECT_R_IN])
    drop_o = L.defect_drop(p[P_RR] * L.wrap(psi), half, depth, p[P_DEFECT_R_OUT])
    return drop_i, drop_o


@njit(cache=True, inline="always")
def _cage_pocket(rel, rel_rate, cb, sb, w_dot, y, p, nq):
    """The pocket angle of Eq 8, Eq 11 (and its rate) with the cage centre where it is and the
    pocket's circumferential clearance (docs/model.md, cage body).

    Pocket j's centre sits at r_m e_r(beta_j) + (x_c, y_c) to first order, so the roller's offset
    along the pocket's tangent e_t = (-sin beta, cos beta) is r_m (w - phi_c) - (x_c, y_c) . e_t;
    a clearance of c_p leaves it free within +-c_p/2."""
    r_m = p[P_RM]
    if p[P_CAGE_BODY] != 0.0:
        i = int(p[P_CAGE_X])
        x_c, y_c = y[i], y[i + 1]
        rel -= (y_c * cb - x_c * sb) / r_m
        rel_rate -= (y[nq + i + 1] * cb - y[nq + i] * sb - (x_c * cb + y_c * sb) * w_dot) / r_m
    return L.dead_band(rel, p[P_POCKET_HALF] / r_m), rel_rate


@njit(cache=True, inline="always")
def _cage_radial(j, cb, sb, w_dot, y, p, Z, nq):
    """The radial pocket force between roller j and the cage body, on the cage along e_r (on the
    roller: its reverse), > 0 where the roller presses the cage outward (docs/model.md, cage
    body): the pocket holds the roller radially as Eq 8 and Eq 11 hold it circumferentially
    (stiffness k_c, the pocket damping), beyond the same play c_p/2.  The roller's offset out of
    its pocket centre is d_j - (x_c, y_c) . e_r(beta_j)."""
    i = int(p[P_CAGE_X])
    x_c, y_c = y[i], y[i + 1]
    rad = y[2 * Z + j] - (x_c * cb + y_c * sb)
    rate = y[nq + 2 * Z + j] - (y[nq + i] * cb + y[nq + i + 1] * sb) - (y_c * cb - x_c * sb) * w_dot
    out, inward = L.pocket(p[P_KC], 1.0, L.dead_band(rad, p[P_POCKET_HALF]), rate, p[P_ZETA_POCKET],
                           p[P_M_POCKET])
    return out - inward


@njit(cache=True, inline="always")
def _cage_land(y, p, Z, nq):
    """The cage-land contact (docs/model.md, cage body): normal force N, friction force F on the
    cage along t = (-n_y, n_x), the unit vector n from the guiding ring's centre to the cage's,
    the side s of the contact (+1 outer land, -1 inner land) and the guiding ring's index in y."""
    i = int(p[P_CAGE_X])
    outer = int(p[P_CAGE_GUIDE]) == GUIDE_OUTER
    g = 3 * Z + 3 if outer else 3 * Z  # x_o or x_i
    ex = y[i] - y[g]
    ey = y[i + 1] - y[g + 1]
    r = math.sqrt(ex * ex + ey * ey)
    s = 1.0 if outer else -1.0
    if r <= p[P_CAGE_CLEAR]:
        return 0.0, 0.0, 1.0, 0.0, s, g
    nx = ex / r
    ny = ey / r
    rate = (y[nq + i] - y[nq + g]) * nx + (y[nq + i + 1] - y[nq + g + 1]) * ny
    w_ring = 0.0 if outer else p[P_OMEGA]  # the outer ring stands, the inner turns with the shaft
    slip = s * (y[nq + 3 * Z + 2] - w_ring) * p[P_LAND_R]  # cage surface against the land, along t
    N, F = L.land(p[P_LAND_K], r - p[P_CAGE_CLEAR], rate, p[P_LAND_ZETA], p[P_CAGE_MASS], p[P_LAND_MU],
                  slip, p[P_VSAT])
    return N, F, nx, ny, s, g


@njit(cache=True, inline="always")
def _land_film(y, p, Z, nq):
    """The guiding land's oil film on the cage (docs/model.md, lubricated contacts): the force
    (cx, cy) of a short journal bearing (laws.short_bearing) between the cage and its guiding
    ring, clearance c_g, along the same centre line as ``_cage_land``, and its Couette moment M on
    the cage (laws.land_couette).  On the outer land the cage is the journal (speed phi_c', the
    ring's 0); on the inner land the shaft is (omega, the cage the bush).  In either case the
    force on the cage is f_n n + f_t t with n from the ring's centre to the cage's, t its +90
    degree turn, and the effective speed phi_c' + omega_ring - 2 (the line of centres' rate)."""
    i = int(p[P_CAGE_X])
    outer = int(p[P_CAGE_GUIDE]) == GUIDE_OUTER
    g = 3 * Z + 3 if outer else 3 * Z
    ex = y[i] - y[g]
    ey = y[i + 1] - y[g + 1]
    vx = y[nq + i] - y[nq + g]
    vy = y[nq + i + 1] - y[nq + g + 1]
    c = p[P_CAGE_CLEAR]
    w_ring = 0.0 if outer else p[P_OMEGA]
    w_c = y[nq + 3 * Z + 2]
    r2 = ex * ex + ey * ey
    if r2 == 0.0:  # centred: only the squeeze term, along the velocity
        f_n, f_t = L.short_bearing(0.0, 1.0, 0.0, p[P_LAND_FILM], c, p[P_LAND_SQUEEZE_CAP])
        return f_n * vx / c, f_n * vy / c, L.land_couette(0.0, w_c - w_ring, p[P_LAND_COUETTE])
    r = math.sqrt(r2)
    nx = ex / r
    ny = ey / r
    phi_dot = (ex * vy - ey * vx) / r2
    eps = r / c
    f_n, f_t = L.short_bearing(eps, (vx * nx + vy * ny) / c, w_c + w_ring - 2.0 * phi_dot,
                               p[P_LAND_FILM], c, p[P_LAND_SQUEEZE_CAP])
    M = L.land_couette(eps, w_c - w_ring, p[P_LAND_COUETTE])
    return f_n * nx - f_t * ny, f_n * ny + f_t * nx, M


@njit(cache=True, inline="always")
def _cage_centre(y, p, Z, nq, fx, fy, dydt):
    """Accelerations of the cage centre (x_c, y_c) under the pocket forces (fx, fy: the reactions
    of Eq 2 and Eq 3's pocket terms), its weight, its unbalance and the land contact, with the
    land's friction torque on the cage (Eq 27) and the land's reaction on the guiding ring (Eq 25
    or Eq 28).  Written into ``dydt`` after the rings' accelerations."""
    i = int(p[P_CAGE_X])
    m_c = p[P_CAGE_MASS]
    ic = 3 * Z + 2
    if p[P_CAGE_UNBAL] != 0.0:  # an unbalance m_u e turning with the cage: m_u e phi_c'^2 e_r(phi_c)
        f_u = p[P_CAGE_UNBAL] * y[nq + ic] * y[nq + ic]
        fx += f_u * math.cos(y[ic])
        fy += f_u * math.sin(y[ic])
    if int(p[P_CAGE_GUIDE]) >= GUIDE_OUTER:
        N, F, nx, ny, s, g = _cage_land(y, p, Z, nq)
        if N != 0.0:
            cx = -N * nx - F * ny  # on the cage: -N n + F t
            cy = -N * ny + F * nx
            fx += cx
            fy += cy
            dydt[nq + ic] += s * p[P_LAND_R] * F / p[P_IC]  # friction torque on the cage
            m_ring = p[P_MOUT] if g == 3 * Z + 3 else p[P_MIN]
            dydt[nq + g] -= cx / m_ring
            dydt[nq + g + 1] -= cy / m_ring
        if p[P_LAND_FILM] != 0.0:  # the land's oil film (docs/model.md, lubricated contacts)
            cx, cy, M = _land_film(y, p, Z, nq)
            fx += cx
            fy += cy
            dydt[nq + ic] += M / p[P_IC]
            g = 3 * Z + 3 if int(p[P_CAGE_GUIDE]) == GUIDE_OUTER else 3 * Z
            m_ring = p[P_MOUT] if g == 3 * Z + 3 else p[P_MIN]
            dydt[nq + g] -= cx / m_ring
            dydt[nq + g + 1] -= cy / m_ring
    dydt[nq + i] = fx / m_c
    dydt[nq + i + 1] = fy / m_c - p[P_G]  # the cage's weight


@njit(cache=True, inline="always")
def entrainment(rev, eta_dot, p):
    """Mean entrainment speeds (u_i, u_o) [m/s] of a roller's inner and outer contact: the mean
    of the two surfaces' speeds relative to the contact, which turns with the roller at rev."""
    u_i = 0.5 * ((p[P_OMEGA] - rev) * p[P_RI] + eta_dot * p[P_RR])
    u_o = 0.5 * (rev * p[P_RO] + eta_dot * p[P_RR])
    return u_i, u_o


@njit(cache=True, inline="always")
def _ehl_tractions(dv_i, dv_o, P_i, P_o, rev, eta_dot, p):
    """EHL traction at the inner and outer contact (laws.ehl_traction)."""
    u_i, u_o = entrainment(rev, eta_dot, p)
    F_i = L.ehl_traction(dv_i, P_i, u_i, p[P_EHL_HALF_I], p[P_LEN], p[P_EHL_FILM_I], p[P_EHL_E],
                         p[P_EHL_ETA0], p[P_EHL_ALPHA], p[P_EHL_THERM], p[P_EHL_LAM], p[P_EHL_G],
                         p[P_EHL_CAP], p[P_FSIGN])
    F_o = L.ehl_traction(dv_o, P_o, u_o, p[P_EHL_HALF_O], p[P_LEN], p[P_EHL_FILM_O], p[P_EHL_E],
                         p[P_EHL_ETA0], p[P_EHL_ALPHA], p[P_EHL_THERM], p[P_EHL_LAM], p[P_EHL_G],
                         p[P_EHL_CAP], p[P_FSIGN])
    return F_i, F_o


@njit(cache=True, inline="always")
def lubricated_drag(j, y, p, Z, nq, P_i, P_o):
    """Magnitudes [N] of the hydrodynamic rolling forces of roller j's inner and outer contact
    (laws.rolling_resistance) and of its drag in the oil-air mixture (laws.roller_drag, at the
    orbit speed r_m w_j-dot through a mixture at rest).  Each rolling force opposes the roller's
    rolling on that ring: on the outer ring the roller's centre moves forward (+e_t), so F_Ro acts
    along -e_t; on the faster inner ring it moves backward, so F_Ri acts along +e_t."""
    w_dot = y[nq + Z + j]
    rev = w_dot if p[P_SLIP_ROLLER] != 0.0 else y[nq + 3 * Z + 2]
    u_i, u_o = entrainment(rev, y[nq + j], p)
    F_Ri = L.rolling_resistance(u_i, P_i, p[P_RR_I])
    F_Ro = L.rolling_resistance(u_o, P_o, p[P_RR_O])
    return F_Ri, F_Ro, L.roller_drag(p[P_RM] * w_dot, p[P_DRAG])


@njit(cache=True, inline="always")
def _roller(j, t, y, p, Z, nq, defect=True, extras=True, damped=True):
    """Angle, its cosine and sine, and the forces on roller j (0-based), as a tuple in the order
    of interface.ROLLER_FORCES.

    The three flags are constants of the caller (``_rhs``), so that code that ``p`` switches off
    is not compiled into the roller loop and the loop has no branch (issue 23): ``defect`` (a
    local defect), ``extras`` (the cage body, the pocket clearance and the lubricated contacts),
    ``damped`` (the raceway contact damping: without it the compression rates and the damping's
    square roots are not computed); with True the values in ``p`` decide, as always.  sin and cos
    of Eq 5's angle by ``elementary.sincos`` (no libm call, within 2 ulp)."""
    base = 2.0 * math.pi * as_float(j) / as_float(Z)  # = 2 pi j / Z exactly as before
    w = y[Z + j]
    w_dot = y[nq + Z + j]
    # Eq 5 as printed (current speed times t), or with the integrated revolution angle
    beta = base + (w_dot * t if p[P_BETA_PAPER] != 0.0 else w)
    sb, cb = sincos(beta)
    d = y[2 * Z + j]
    x_i = y[3 * Z]
    y_i = y[3 * Z + 1]
    phi_c = y[3 * Z + 2]
    x_o = y[3 * Z + 3]
    y_o = y[3 * Z + 4]
    outer_rel = p[P_OUTER_REL]
    drop_i, drop_o = _defect_drops(j, t, beta, y, p, Z) if defect else (0.0, 0.0)
    # Eq 18 (inner) and Eq 24 (outer: as printed Gamma_o = d_j, or relative to the outer ring),
    # each less half the radial clearance P_d/2 (docs/model.md, clearance) and any defect
    gap_i = x_i * cb + y_i * sb - d - p[P_GAP] - drop_i
    gap_o = d - outer_rel * (x_o * cb + y_o * sb) - p[P_GAP] - drop_o
    if damped:
        zeta = p[P_ZETA]
        # compression rates d Gamma / dt, for the contact damping (unused where zeta = 0: the law
        # selects the elastic force; computed all the same, so that the loop has no branch)
        v_d = y[nq + 2 * Z + j]
        vx_i, vy_i = y[nq + 3 * Z], y[nq + 3 * Z + 1]
        vx_o, vy_o = y[nq + 3 * Z + 3], y[nq + 3 * Z + 4]
        rate_i = vx_i * cb + vy_i * sb + (y_i * cb - x_i * sb) * w_dot - v_d
        rate_o = v_d - outer_rel * (vx_o * cb + vy_o * sb + (y_o * cb - x_o * sb) * w_dot)
        P_i = L.damped_hertz(p[P_KI], gap_i, rate_i, zeta, p[P_M])  # Eq 16, Eq 17
        P_o = L.damped_hertz(p[P_KO], gap_o, rate_o, zeta, p[P_M])  # Eq 22, Eq 23
    else:  # zeta = 0: damped_hertz would select this very value (the same operations)
        P_i = L.hertz(p[P_KI], gap_i)  # Eq 16, Eq 17
        P_o = L.hertz(p[P_KO], gap_o)  # Eq 22, Eq 23
    # Eq 8, Eq 9, Eq 11, Eq 12: the angle measured from the roller's own pocket (or, as printed, absolute)
    rel = w - phi_c + p[P_POCKET_ABS] * base
    rel_rate = w_dot - y[nq + 3 * Z + 2]
    if extras and (p[P_CAGE_BODY] != 0.0 or p[P_POCKET_HALF] != 0.0):  # docs/model.md, cage body
        rel, rel_rate = _cage_pocket(rel, rel_rate, cb, sb, w_dot, y, p, nq)
    P_fc, P_rc = L.pocket(p[P_KC], p[P_RM], rel, rel_rate, p[P_ZETA_POCKET], p[P_M_POCKET])
    P_cr = 0.0
    if extras and p[P_CAGE_BODY] != 0.0:
        P_cr = _cage_radial(j, cb, sb, w_dot, y, p, Z, nq)
    # Eq 14 and Eq 20, with the roller's own revolution speed or, as printed, the cage speed
    rev = w_dot if p[P_SLIP_ROLLER] != 0.0 else y[nq + 3 * Z + 2]
    eta_dot = y[nq + j]
    dv_i = p[P_OMEGA] * p[P_RI] - eta_dot * p[P_RR] - rev * p[P_RI]  # Eq 14
    dv_o = rev * p[P_RO] - eta_dot * p[P_RR]  # Eq 20
    F_i = L.traction(dv_i, P_i, p[P_MUMAX], p[P_VSAT], p[P_FSIGN])  # Eq 13, Eq 15
    F_o = L.traction(dv_o, P_o, p[P_MUMAX], p[P_VSAT], p[P_FSIGN])  # Eq 19, Eq 21
    if extras and p[P_LUB] != 0.0:  # EHL traction instead of Eq 15 / Eq 21 (docs/model.md, lubricated)
        F_i, F_o = _ehl_tractions(dv_i, dv_o, P_i, P_o, rev, eta_dot, p)
    return cb, sb, (P_i, P_o, F_i, F_o, P_fc, P_rc, P_cr)  # in the order of interface.ROLLER_FORCES


@njit(cache=True, inline="always")
def load_force(t, p):
    """Eq 26, F = F_a sin(2 pi n/60 t); or the constant F_a."""
    if p[P_LOAD_SINE] != 0.0:
        return p[P_FA] * math.sin(p[P_OMEGA] * t)
    return p[P_FA]


#: Rollers per pass of the roller loop (the length of ``_rhs``'s scratch arrays)
BLOCK = 16


@intrinsic
def _stack_block(typingctx):
    """Pointer to ``BLOCK`` float64 on the stack of the calling function: a scratch array that
    costs no allocation and that no other thread sees (ensembles run members in threads)."""
    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, ir.DoubleType(), size=BLOCK)

    return types.CPointer(types.float64)(), codegen


@njit(cache=True, inline="always")
def _rings(t, y, p, dydt, Z, nq, extras, sum_xi, sum_yi, sum_c, sum_xo, sum_yo, sum_xc, sum_yc):
    """The accelerations of the inner ring (Eq 25), the cage (Eq 27), the outer ring and pedestal
    (Eq 28) and, with the cage body, of the cage centre, from the rollers' sums, into ``dydt``."""
    g = p[P_G]
    if extras and p[P_LUB] != 0.0 and p[P_LAND_FILM] == 0.0:  # the guiding land in the oil-air mixture
        sum_c -= L.cage_drag(y[nq + 3 * Z + 2], p[P_CAGE_DRAG])
    ring_g = p[P_RING_G] * g
    F = load_force(t, p)  # Eq 26
    if p[P_UNBALANCE] != 0.0:  # a rotating unbalance m_u e omega^2 (docs/model.md, loads)
        f_u = p[P_UNBALANCE] * p[P_OMEGA] * p[P_OMEGA]
        sum_xi += f_u * math.cos(p[P_OMEGA] * t)
        sum_yi += f_u * math.sin(p[P_OMEGA] * t)
    dydt[nq + 3 * Z] = sum_xi / p[P_MIN]  # Eq 25
    dydt[nq + 3 * Z + 1] = (sum_yi - F) / p[P_MIN] - ring_g
    dydt[nq + 3 * Z + 2] = sum_c / p[P_IC]  # Eq 27
    x_o = y[3 * Z + 3]
    y_o = y[3 * Z + 4]
    v_xo = y[nq + 3 * Z + 3]
    v_yo = y[nq + 3 * Z + 4]
    dydt[nq + 3 * Z + 3] = (sum_xo - p[P_C] * v_xo - p[P_K] * x_o) / p[P_MOUT]  # Eq 28
    dydt[nq + 3 * Z + 4] = (sum_yo - p[P_C] * v_yo - p[P_K] * y_o) / p[P_MOUT] - ring_g
    if extras and p[P_CAGE_BODY] != 0.0:  # the cage centre (docs/model.md, cage body)
        _cage_centre(y, p, Z, nq, sum_xc, sum_yc, dydt)


@njit(cache=True, inline="always")
def _rhs(t, y, p, dydt, defect, extras, damped):
    """Body of ``rhs``, with the flags of ``_roller`` as constants.

    The roller loop runs in passes of ``BLOCK`` rollers and writes each roller's accelerations and
    its terms of the ring and cage sums into stack scratch; the sums are then taken in roller
    order (the order of one loop over the rollers, so no reassociation).  With ``defect`` and
    ``extras`` off the pass has no call and no branch, and LLVM vectorises it (AVX2: 4 rollers
    per instruction); ``damped`` off leaves out the contact damping's terms."""
    Z = min(max(int(p[P_Z]), 0), 1 << 20)  # known >= 0: the indices need no wraparound test
    nq = int(p[P_NQ])
    m, r_m, mu_c, g = p[P_M], p[P_RM], p[P_MUC], p[P_G]
    # reciprocals once per call: a multiplication in the roller loop instead of a division
    spin_per_force = p[P_RR] / p[P_JR]
    inv_mrm = 1.0 / (m * r_m)
    inv_m = 1.0 / m
    for i in range(nq):
        dydt[i] = y[nq + i]
    a_spin = carray(_stack_block(), BLOCK)  # the rollers' accelerations (Eq 1, 2, 3), copied to
    a_rev = carray(_stack_block(), BLOCK)  # dydt after the pass: stores that cannot alias y or p
    a_rad = carray(_stack_block(), BLOCK)
    f_xi = carray(_stack_block(), BLOCK)
    f_yi = carray(_stack_block(), BLOCK)
    f_c = carray(_stack_block(), BLOCK)
    f_xo = carray(_stack_block(), BLOCK)
    f_yo = carray(_stack_block(), BLOCK)
    f_xc = carray(_stack_block(), BLOCK)
    f_yc = carray(_stack_block(), BLOCK)
    sum_xi = 0.0
    sum_yi = 0.0
    sum_c = 0.0
    sum_xo = 0.0
    sum_yo = 0.0
    sum_xc = 0.0
    sum_yc = 0.0
    for j0 in range(0, Z, BLOCK):
        n = min(BLOCK, Z - j0)
        for k in range(n):
            j = j0 + k
            cb, sb, f = _roller(j, t, y, p, Z, nq, defect, extras, damped)
            P_i, P_o, F_i, F_o, P_fc, P_rc, P_cr = f
            F_fc = mu_c * P_fc  # Eq 7
            F_rc = mu_c * P_rc  # Eq 10
            w_dot = y[nq + Z + j]
            F_m = m * r_m * w_dot * w_dot  # Eq 6
            # Eq 1: J eta'' = (F_i + F_o - F_fc - F_rc) r_r, J = m r_r^2 (paper) or m r_r^2 / 2
            a_spin[k] = (F_i + F_o - F_fc - F_rc) * spin_per_force
            # Eq 2
            a_rev[k] = (F_i - F_o - m * g * cb - P_fc + P_rc) * inv_mrm
            # Eq 3
            a_rad[k] = (P_i - P_o - m * g * sb - F_fc + F_rc + F_m - P_cr) * inv_m
            f_xi[k] = -P_i * cb + F_i * sb  # Eq 25
            f_yi[k] = -P_i * sb - F_i * cb
            f_c[k] = (P_fc - P_rc) * r_m  # Eq 27
            f_xo[k] = P_o * cb - F_o * sb  # Eq 28
            f_yo[k] = P_o * sb + F_o * cb
            # on the cage body: Eq 2, Eq 3's pocket terms reversed, and the radial pocket force
            f_xc[k] = (P_rc - P_fc) * sb + (F_fc - F_rc) * cb + P_cr * cb
            f_yc[k] = (P_fc - P_rc) * cb + (F_fc - F_rc) * sb + P_cr * sb
            if extras and p[P_LUB] != 0.0:  # rolling forces (each against the rolling on its ring), drag
                F_Ri, F_Ro, F_D = lubricated_drag(j, y, p, Z, nq, P_i, P_o)
                a_rev[k] += (F_Ri - F_Ro - F_D) * inv_mrm
                f_xi[k] += F_Ri * sb  # the inner ring: -F_Ri e_t, a resisting torque on the shaft
                f_yi[k] -= F_Ri * cb
                f_xo[k] -= F_Ro * sb  # the outer ring: +F_Ro e_t, dragged along
                f_yo[k] += F_Ro * cb
        for k in range(n):
            dydt[nq + j0 + k] = a_spin[k]
            dydt[nq + Z + j0 + k] = a_rev[k]
            dydt[nq + 2 * Z + j0 + k] = a_rad[k]
        for k in range(n):  # the sums in roller order
            sum_xi += f_xi[k]
            sum_yi += f_yi[k]
            sum_c += f_c[k]
            sum_xo += f_xo[k]
            sum_yo += f_yo[k]
            sum_xc += f_xc[k]
            sum_yc += f_yc[k]
    _rings(t, y, p, dydt, Z, nq, extras, sum_xi, sum_yi, sum_c, sum_xo, sum_yo, sum_xc, sum_yc)


@njit(cache=True, inline="always")
def _is_plain(p):
    """Whether the roller loop may run without the defect and the extras (``_roller``)."""
    return (p[P_DEFECT] == 0.0 and p[P_CAGE_BODY] == 0.0 and p[P_POCKET_HALF] == 0.0
            and p[P_LUB] == 0.0)


# error_model "numpy": a division does not test its divisor for zero (Python's ZeroDivisionError
# would be an exit from the roller loop, which stops the vectoriser); every divisor here is a
# parameter that Params checks to be > 0, or a sum of them.
@njit(RHS_SIG, cache=True, error_model="numpy")
def rhs(t, y, p, dydt):
    """dy/dt of the bearing-pedestal system, Eq 29, written into ``dydt`` (no allocation).

    sin, cos and the Hertz power by ``elementary`` (no libm call); a plain bearing (no defect, no
    cage body, no pocket clearance, not lubricated: the paper, consistent and engineering
    variants and the ablation) takes a roller loop that LLVM vectorises, and an undamped one (the
    paper's bearing) a loop without the damping's compression rates and square roots (issue 23,
    docs/reproduction.md "RHS cost")."""
    if not _is_plain(p):
        _rhs(t, y, p, dydt, True, True, True)
    elif p[P_ZETA] != 0.0:  # the engineering bearing: contact damping
        _rhs(t, y, p, dydt, False, False, True)
    else:  # the paper's bearing (paper, consistent, the ablation and the ensembles)
        _rhs(t, y, p, dydt, False, False, False)


@njit(cache=True)
def observe(times, states, p, accel, forces):
    """For each sample: the accelerations dy/dt (from the equations of motion, not from
    differencing) into ``accel`` and the per-roller forces (interface.ROLLER_FORCES: P_i, P_o,
    F_i, F_o, P_fc, P_rc) into ``forces[k, :, j]``."""
    Z = int(p[P_Z])
    nq = int(p[P_NQ])
    for k in range(times.shape[0]):
        rhs(times[k], states[k], p, accel[k])
        for j in range(Z):
            cb, sb, f = _roller(j, times[k], states[k], p, Z, nq)
            for n in range(N_ROLLER_FORCES):
                forces[k, n, j] = f[n]


@njit(cache=True)
def observe_bodies(times, states, p, out):
    """For each sample, the observables of the optional bodies (interface.BODY_OUTPUTS) into
    ``out[k, :]``: the cage-land normal force and the land friction force on the cage; with the
    land's oil film, its force's magnitude, its Couette moment on the cage and the force's x, y."""
    Z = int(p[P_Z])
    nq = int(p[P_NQ])
    for k in range(times.shape[0]):
        for n in range(N_BODY_OUTPUTS):
            out[k, n] = 0.0
        if p[P_CAGE_BODY] != 0.0 and p[P_CAGE_GUIDE] >= GUIDE_OUTER:
            N, F, nx, ny, s, g = _cage_land(states[k], p, Z, nq)
            out[k, 0] = N
            out[k, 1] = F
            if p[P_LAND_FILM] != 0.0:  # the same film _cage_centre applies
                cx, cy, M = _land_film(states[k], p, Z, nq)
                out[k, 2] = math.hypot(cx, cy)
                out[k, 3] = M
                out[k, 4] = cx
                out[k, 5] = cy


def rhs_numpy_call(t: float, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Allocating convenience wrapper: dy/dt as a new array (for scipy and tests)."""
    out = np.empty_like(y)
    rhs(t, y, p, out)
    return out

