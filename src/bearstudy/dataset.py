"""The layout of a run's Dataset: sampled states, accelerations from the equations of motion,
contact forces, the metrics of Sect 4.1 and Eqs 30-33, and every parameter and setting as attrs.

``build_dataset`` lays out a finished run; ``diverged_dataset`` the same layout for a run that
the solver gave up on (its metrics NaN, its time series NaN from the fault on).
"""

from __future__ import annotations

import warnings
from dataclasses import asdict
from importlib.metadata import version
from typing import Any

import numpy as np
import xarray as xr

from . import interface as I
from . import kernels as K
from . import metrics as M
from .params import FIELDS, Params
from .settings import SolverSettings

SIGNALS = ("ax_o", "ay_o", "ax_i", "ay_i")
#: The steady-state metrics: one value per signal or per run, NaN for a diverged run.
METRICS = ("ptp", "rms", "rm", "kurtosis", "roller_slip", "roller_slip_rate", "cage_slip_rate",
           "roller_displacement")


def _var(data, dims, units, long_name, **attrs) -> xr.Variable:
    return xr.Variable(dims, data, attrs={"units": units, "long_name": long_name, **attrs})


def param_attrs(params: Params) -> dict[str, Any]:
    """``param_<name>`` for every field of ``params.FIELDS`` (booleans as 0/1 for netCDF)."""
    out = {}
    for name in FIELDS:
        value = getattr(params, name)
        out[f"param_{name}"] = int(value) if isinstance(value, (bool, np.bool_)) else value
    return out


def state_variables(states: np.ndarray, accel: np.ndarray, Z: int, bodies=(),
                    table=None) -> dict[str, xr.Variable]:
    """The dataset variables of the state blocks (interface.BLOCKS' ``store``): positions ('q'),
    velocities ('v') and accelerations from the equations of motion ('a')."""
    L = I.layout(Z, bodies, table)
    nq = L["nq"]
    data: dict[str, xr.Variable] = {}
    for block in I.blocks(bodies, table):
        i = L[block.name]
        dims = ("time", "roller") if block.per_roller else ("time",)
        for kind, name, units, long_name in block.store:
            src = {"q": states[:, :nq], "v": states[:, nq:], "a": accel[:, nq:]}[kind]
            data[name] = _var(src[:, i], dims, units, long_name)
    return data


def force_variables(values: np.ndarray, table, dims: tuple[str, ...], bodies=()) -> dict[str, xr.Variable]:
    """The stored rows of a force table (interface.ROLLER_FORCES: values[time, row, roller];
    interface.BODY_OUTPUTS: values[time, row])."""
    return {o.name: _var(values[:, k], dims, o.units, o.long_name)
            for k, o in I.stored_outputs(table, bodies)}


def build_dataset(params: Params, settings: SolverSettings, times: np.ndarray,
                  states: np.ndarray, stats: dict[str, Any]) -> xr.Dataset:
    """Sampled states, accelerations from the equations of motion, forces, metrics, attrs."""
    Z = params.Z
    bodies = I.bodies_of(params)
    L = I.layout(Z, bodies)
    p = params.to_array()
    accel = np.empty_like(states)
    forces = np.empty((times.size, K.N_ROLLER_FORCES, Z))
    K.observe(times, states, p, accel, forces)
    data = state_variables(states, accel, Z, bodies)
    T, R = ("time",), ("time", "roller")
    data["pocket_angle"] = _var(states[:, L["w"]] - states[:, [L["phi_c"]]], R, "rad",
                                "roller angle from its cage pocket centre")
    base = 2.0 * np.pi * np.arange(Z) / Z  # Eq 5: as the model uses it (integrated or as printed)
    w = data["orbit_speed"].values * times[:, None] if params.beta == "paper" else states[:, L["w"]]
    data["roller_angle"] = _var(base + w, R, "rad", "roller angle beta_j from the x axis, Eq 5")
    data.update(force_variables(forces, I.ROLLER_FORCES, R))
    if bodies:
        observed = np.empty((times.size, I.N_BODY_OUTPUTS))
        K.observe_bodies(times, states, p, observed)
        data.update(force_variables(observed, I.BODY_OUTPUTS, T, bodies))
    # ---- metrics (Sect 4.1 and Eqs 30-33)
    sig = np.stack([data[s].values for s in SIGNALS])
    S = ("signal",)
    data["ptp"] = _var(M.ptp(sig), S, "m s-2", "peak-to-peak acceleration")
    data["rms"] = _var(M.rms(sig), S, "m s-2", "RMS acceleration")
    data["rm"] = _var(M.rectified_mean(sig), S, "m s-2", "rectified mean acceleration")
    data["kurtosis"] = _var(M.kurtosis(sig), S, "1", "kurtosis of acceleration (Pearson)")
    spin = data["spin_speed"].values.mean(axis=0)
    data["roller_slip"] = _var(M.slip_rate(params.spin_pure, spin), ("roller",), "%",
                               "roller slip rate, Eq 30, time mean per roller")
    data["roller_slip_rate"] = _var(M.slip_rate(params.spin_pure, spin.mean()), (), "%",
                                    "roller slip rate, Eq 30, mean over rollers and time")
    data["cage_slip_rate"] = _var(M.slip_rate(params.cage_pure, data["cage_speed"].values.mean()),
                                  (), "%", "cage slip rate, Eq 32, time mean")
    data["roller_displacement"] = _var(states[:, L["d"]].max(), (), "m",
                                       "largest roller radial displacement (Fig 10)")
    if "cage" in bodies:
        ring = "i" if params.cage_guidance == "inner_land" else "o"  # the guiding ring (the housing)
        ex, ey = (data[f"{a}_c"].values - data[f"{a}_{ring}"].values for a in ("x", "y"))
        data["cage_eccentricity"] = _var(np.hypot(ex, ey), T, "m",
                                         "cage centre's distance from the guiding ring's centre")
        data["cage_whirl_ratio"] = _var(
            M.whirl_ratio(ex, ey, times, data["cage_speed"].values), (), "1",
            "cage whirl frequency ratio: whirl speed of the cage centre about the guiding ring's centre "
            "over the mean cage speed")
    if params.lubrication == "ehl":  # film, Lambda, slip in/out of the load zone, power losses
        from .ehl import lubricated_variables

        data.update(lubricated_variables(params, states, forces, times))
    ds = xr.Dataset(data, coords={
        "time": ("time", times, {"units": "s", "long_name": "time"}),
        "roller": ("roller", np.arange(1, Z + 1), {"units": "1", "long_name": "roller number j"}),
        "signal": ("signal", np.array(SIGNALS, dtype=object), {"long_name": "acceleration signal"}),
    })
    attrs: dict[str, Any] = param_attrs(params)
    attrs.update({f"solver_{k}": v for k, v in asdict(settings).items() if k != "atol"})
    attrs.update({f"solver_atol_{k}": v for k, v in settings.atol.items()})
    attrs.update(stats)
    attrs.update({"variant": params.variant, "bearstudy_version": version("bearstudy"),
                  "title": f"bearstudy run: {params.speed:g} r/min, {params.load:g} N, "
                           f"{params.gravity:g} g, {params.variant} model",
                  "Conventions": "CF-1.10"})
    attrs.update({f"frequency_{k}": v for k, v in params.frequencies.items()})
    ds.attrs.update(attrs)
    return ds


def diverged_dataset(params: Params, settings: SolverSettings, err: RuntimeError) -> xr.Dataset:
    """The layout of a finished run for one that diverged: the samples before the fault, NaN
    after it, no steady-state metric, and attrs that say when and how it failed.  ``err`` is a
    ``simulate.SimulationError`` (its t, h, components and partial samples; not imported here:
    simulate imports this module)."""
    times = settings.sample_times()
    states = np.full((times.size, 2 * I.coords_of(params.Z, I.bodies_of(params))), np.nan)
    n_ok = 0
    if err.partial is not None:
        n_ok = err.partial[1].shape[0]
        states[:n_ok] = err.partial[1]
    # the wall time integrated up to the fault, where the fault came from the integrator
    stats = {"n_accepted": -1, "n_rejected": -1, "n_rhs": -1,
             "wall_time_integrate": float(getattr(err, "wall_time_integrate", np.nan))}
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # NaN samples: the metrics are replaced below
        ds = build_dataset(params, settings, times, states, stats)
    for name in METRICS:
        ds[name] = ds[name].where(False)  # no steady-state metric exists for a diverged run
    ds.attrs.update(status="diverged", failure=str(err), failure_time=err.t, failure_step=err.h,
                    failure_components=", ".join(err.components), samples_before_failure=n_ok)
    return ds
