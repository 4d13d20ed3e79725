"""Film thickness, Lambda, slip in and out of the load zone and the lubricant's power losses of
a lubricated run, from its stored states and forces, vectorised (docs/model.md, lubricated
contacts).  The film is a function of each contact's load and entrainment speed, so it is
computed after the run, with the same laws the kernel uses (``laws.PH_CENTRAL``,
``laws.PH_MINIMUM``, Gupta's thermal factor at the contact's own slide-to-roll ratio).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from . import interface as I
from . import kernels as K
from . import laws as L
from . import lubricant
from .metrics import slip_rate


def _v(data, dims, units, long_name) -> xr.Variable:
    return xr.Variable(dims, data, {"units": units, "long_name": long_name})


def film(params, load, u, slide, coeffs, side: int) -> np.ndarray:
    """Pan & Hamrock film [m] x Gupta's thermal factor, elementwise over arrays of contact load
    [N], entrainment speed [m/s] and slide [m/s]; 0 where unloaded or not entrained."""
    c, a_w, b_u, g_g = coeffs
    oil, E = params.oil, lubricant.E_REDUCED
    R = params.contact_radii[side]
    w = np.clip(load, 0.0, None) / params.l
    ok = (w > 0) & (u > 0)
    W = np.where(ok, w, 1.0) / (E * R)
    U = oil["eta0"] * np.where(ok, u, 1.0) / (E * R)
    h = R * c * W**a_w * U**b_u * (oil["alpha"] * E) ** g_g
    Lt = oil["beta"] * oil["eta0"] * np.where(ok, u, 0.0) ** 2 / lubricant.CONDUCTIVITY
    p_h = np.sqrt(np.where(ok, w, 0.0) * E / (2.0 * math.pi * R))  # Hertz line contact, E' = 2 E*
    srr = np.abs(slide) / np.where(ok, u, 1.0)
    phi = (1.0 - 13.2 * p_h / E * Lt**0.42) / (1.0 + 0.213 * (1.0 + 2.23 * srr**0.83) * Lt**0.64)
    return np.where(ok, h * np.clip(phi, 0.05, 1.0), 0.0)


def lubricated_variables(params, states: np.ndarray, forces: np.ndarray,
                         times: np.ndarray | None = None) -> dict[str, xr.Variable]:
    """The dataset variables of a lubricated run (module docstring); ``times`` only where the
    roller angle is Eq 5 as printed (``beta = 'paper'``)."""
    Z = params.Z
    lay = K.layout(Z)
    nq = lay["nq"]
    eta_dot = states[:, nq + lay["eta"].start:nq + lay["eta"].stop]
    w_dot = states[:, nq + lay["w"].start:nq + lay["w"].stop]
    rev = w_dot if params.slip_speed == "roller" else states[:, [nq + lay["phi_c"]]]
    omega = params.omega_shaft
    u_i = 0.5 * ((omega - rev) * params.r_i + eta_dot * params.r_r)
    u_o = 0.5 * (rev * params.r_o + eta_dot * params.r_r)
    dv_i = omega * params.r_i - eta_dot * params.r_r - rev * params.r_i  # Eq 14
    dv_o = rev * params.r_o - eta_dot * params.r_r  # Eq 20
    P_i, P_o, F_i, F_o = forces[:, 0], forces[:, 1], forces[:, 2], forces[:, 3]
    R = ("time", "roller")
    out: dict[str, xr.Variable] = {}
    sigma = math.hypot(params.roughness_race, params.roughness_roller)
    h_min = {}
    contacts = (("i", P_i, u_i, dv_i, "inner"), ("o", P_o, u_o, dv_o, "outer"))
    for side, (k, P, u, dv, name) in enumerate(contacts):
        h_c = film(params, P, u, dv, L.PH_CENTRAL, side)
        h_min[k] = film(params, P, u, dv, L.PH_MINIMUM, side)
        out[f"film_central_{k}"] = _v(h_c, R, "m", f"central EHL film thickness, {name} race contact "
                                                   "(Pan & Hamrock 1989, Gupta et al. 1992 thermal factor)")
        out[f"film_min_{k}"] = _v(h_min[k], R, "m", f"minimum EHL film thickness, {name} race contact")
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(P > 0, h_min[k] / sigma, np.nan) if sigma > 0 else np.full_like(P, np.inf)
        out[f"lambda_{k}"] = _v(lam, R, "1", f"film parameter Lambda = h_min / sigma, {name} race contact "
                                             "(NaN where unloaded)")
    # the most loaded contact: the inner or outer contact with the largest time-mean load
    loads = np.stack([P_i.mean(axis=0), P_o.mean(axis=0)])
    side, j = np.unravel_index(int(np.argmax(loads)), loads.shape)
    k = "io"[side]
    out["film_min_loaded"] = _v(float(h_min[k][:, j].mean()), (), "m",
                                "time-mean minimum film thickness of the most loaded contact")
    out["lambda_loaded"] = _v(float(h_min[k][:, j].mean()) / sigma if sigma > 0 else math.inf, (), "1",
                              "Lambda of the most loaded contact (time-mean minimum film / sigma)")
    loaded = P_i > 0
    with np.errstate(invalid="ignore"):
        spin_in = eta_dot[loaded].mean() if loaded.any() else np.nan
        spin_out = eta_dot[~loaded].mean() if (~loaded).any() else np.nan
    out["roller_slip_in_zone"] = _v(slip_rate(params.spin_pure, spin_in), (), "%",
                                    "roller slip rate (Eq 30) of the rollers in the load zone (P_i > 0)")
    out["roller_slip_out_zone"] = _v(slip_rate(params.spin_pure, spin_out), (), "%",
                                     "roller slip rate (Eq 30) of the rollers outside the load zone")
    # power: traction dissipates F dv at each contact (sliding); the rolling forces, the drag and
    # the cage's land (its film, or the Petroff moment) dissipate what lubricant_powers counts
    out["traction_power"] = _v(float(np.mean(np.sum(F_i * dv_i + F_o * dv_o, axis=1))), (), "W",
                               "time-mean power dissipated by raceway traction (sliding)")
    powers = lubricant_powers(params, states, forces, times)
    drag = powers["rolling"] + powers["drag"] + powers["land"]
    out["drag_power"] = _v(float(np.mean(drag)), (), "W",
                           "time-mean power dissipated by the rolling forces, roller drag and the cage's "
                           "land (its oil film, or the Petroff moment without one)")
    out["cage_land_power"] = _v(float(np.mean(powers["land"])), (), "W",
                                "time-mean power dissipated at the cage's guiding land by the lubricant "
                                "(its oil film, or the Petroff moment without one)")
    if "film_force" in powers:  # a lubricated land-guided cage (docs/model.md, lubricated contacts)
        f = powers["film_force"]
        out["cage_land_film_force_mean"] = _v(float(f.mean()), (), "N",
                                              "time-mean magnitude of the land's oil film force on the cage")
        out["cage_land_film_force_max"] = _v(float(f.max()), (), "N",
                                             "largest magnitude of the land's oil film force on the cage")
        out["cage_land_film_moment_mean"] = _v(float(powers["film_moment"].mean()), (), "N m",
                                               "time-mean Couette moment of the land's oil film on the "
                                               "cage, along its rotation")
    return out


def lubricant_powers(params, states: np.ndarray, forces: np.ndarray,
                     times: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Per sample [W], the power of the lubricant's forces other than traction, exactly as the
    kernel applies them (kernels.rhs, lubricated_drag, _cage_centre, _land_film):

    * ``rolling``, ``drag``, ``land``: what each dissipates (>= 0 but for the land film's wedge,
      which can feed a whirl): minus its power on every member, the rings' prescribed rotation
      included.  A rolling force acts on the roller's centre (F_Ri along +e_t, F_Ro along -e_t)
      and its reaction on the ring's point there (inner: turning at omega r_m e_t and translating
      with the shaft; outer: translating with the pedestal): F_Ri (omega r_m + e_t.v_i - r_m w')
      and F_Ro (r_m w' - e_t.v_o).  The drag F_D = drag_c v|v| on the orbit: F_D v.  The land: with
      the land's oil film (a lubricated land-guided cage) its Couette moment M on the cage (the
      reaction on the ring, which turns at omega_ring) and its force f on the cage (the reaction on
      the ring's centre): -M (phi_c' - omega_ring) - f.(v_c - v_ring); without it, the Petroff
      moment's cage_c phi_c'^2 (kernels.rhs applies one or the other, never both).
    * with the land's film, ``film_force`` and ``film_moment``: its force's magnitude and its
      Couette moment on the cage (interface.BODY_OUTPUTS).
    * ``states``: the same forces' power on the state's velocities only (what the equations of
      motion see: tests/test_lubricated.py checks it against the kernel's accelerations).
    """
    from .interface import bodies_of, layout

    Z = params.Z
    bodies = bodies_of(params)
    lay = layout(Z, bodies)
    nq = lay["nq"]
    p = params.to_array()
    def v_of(name):  # the velocities of one block
        i = lay[name]
        return states[:, nq + i.start:nq + i.stop] if isinstance(i, slice) else states[:, nq + i]

    eta_dot, w_dot = v_of("eta"), v_of("w")
    rev = w_dot if params.slip_speed == "roller" else v_of("phi_c")[:, None]
    omega = params.omega_shaft
    u_i = 0.5 * ((omega - rev) * params.r_i + eta_dot * params.r_r)
    u_o = 0.5 * (rev * params.r_o + eta_dot * params.r_r)
    P_i, P_o = forces[:, 0], forces[:, 1]
    F_Ri = np.vectorize(L.rolling_resistance)(u_i, P_i, p[K.P_RR_I])
    F_Ro = np.vectorize(L.rolling_resistance)(u_o, P_o, p[K.P_RR_O])
    v = params.r_m * w_dot
    F_D = p[K.P_DRAG] * v * np.abs(v)  # laws.roller_drag
    base = 2.0 * np.pi * np.arange(Z) / Z
    if params.beta == "paper":  # Eq 5 as printed
        if times is None:
            raise ValueError("lubricant_powers: times are needed with beta = 'paper'")
        beta = base + w_dot * np.asarray(times)[:, None]
    else:
        beta = base + states[:, lay["w"]]
    e_tx, e_ty = -np.sin(beta), np.cos(beta)
    t_i = e_tx * v_of("x_i")[:, None] + e_ty * v_of("y_i")[:, None]  # e_t . v_i
    t_o = e_tx * v_of("x_o")[:, None] + e_ty * v_of("y_o")[:, None]
    rolling = (F_Ri * (omega * params.r_m + t_i - v) + F_Ro * (v - t_o)).sum(axis=1)
    drag = (F_D * v).sum(axis=1)
    on_states = ((F_Ri - F_Ro - F_D) * v - F_Ri * t_i + F_Ro * t_o).sum(axis=1)
    w_c = v_of("phi_c")
    if "land_film" in bodies:
        observed = np.empty((states.shape[0], K.N_BODY_OUTPUTS))
        K.observe_bodies(np.zeros(states.shape[0]), states, p, observed)
        names = [o.name for o in I.BODY_OUTPUTS]
        M = observed[:, names.index("cage_land_film_moment")]
        fx = observed[:, names.index("cage_land_film_fx")]
        fy = observed[:, names.index("cage_land_film_fy")]
        ring = "i" if params.cage_guidance == "inner_land" else "o"
        w_ring = omega if ring == "i" else 0.0
        f_v = fx * (v_of("x_c") - v_of(f"x_{ring}")) + fy * (v_of("y_c") - v_of(f"y_{ring}"))
        land = -M * (w_c - w_ring) - f_v
        on_states = on_states + M * w_c + f_v
        extra = {"film_force": observed[:, names.index("cage_land_film_force")], "film_moment": M}
    else:
        M_p = np.vectorize(L.cage_drag)(w_c, p[K.P_CAGE_DRAG])
        land = M_p * w_c
        on_states = on_states - M_p * w_c
        extra = {}
    return {"rolling": rolling, "drag": drag, "land": land, "states": on_states, **extra}
