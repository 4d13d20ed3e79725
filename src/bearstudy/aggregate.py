"""A study's runs -> one Dataset with the study's grid as dimensions (``ds.sel(speed=3000)``)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from .engineering import EXTRAS
from .io import open_result
from .params import FIELDS
from .plans import Study
from .studies import CAUSES

#: What an aggregated study keeps of each run: the metrics and the ring accelerations (the
#: causes keep the metrics only: their runs differ in length and sampling).
SUMMARY_VARS = ("ptp", "rms", "rm", "kurtosis", "roller_slip_rate", "cage_slip_rate",
                "roller_displacement", "ax_o", "ay_o", "ax_i", "ay_i")


def _coord_attrs(dim: str) -> dict[str, str]:
    if dim == "variant":
        return {"long_name": "model variant (docs/model.md)"}
    if dim == "cause":
        return {"long_name": "change to the validation case"}
    spec = FIELDS[dim]
    return {"units": spec.unit, "long_name": spec.long_name}


def aggregate(study: Study, paths: Mapping[str, str]) -> xr.Dataset:
    """One Dataset for a study: the metrics and ring accelerations of every case, with the
    study's grid as dimensions (``ds.sel(speed=3000)``).  ``paths`` maps case name to store."""
    missing = sorted(set(study.cases) - set(paths))
    if missing:
        raise ValueError(f"study {study.name}: no result for case {missing[0]}")
    parts = []
    failures: dict[str, str] = {}
    walls: dict[str, float] = {}
    param_attrs: dict[str, dict[str, Any]] = {}
    for name, case in study.cases.items():
        ds = open_result(paths[name], load=False)  # lazily: only the kept variables are read
        keep = [v for v in SUMMARY_VARS if study.name != CAUSES or "time" not in ds[v].dims]
        part = ds[keep].drop_vars(["roller", "time"] if study.name == CAUSES else "roller",
                                  errors="ignore").load()
        diverged = ds.attrs.get("status", "ok") != "ok"
        part["diverged"] = xr.Variable((), np.int8(diverged), {
            "long_name": "the run has no result (a solver fault, or no equilibrium start)",
            "flag_values": np.array([0, 1], np.int8),
            "flag_meanings": "ok diverged"})
        part["failure_time"] = xr.Variable((), float(ds.attrs.get("failure_time", np.nan)), {
            "units": "s", "long_name": "simulated time of the solver fault"})
        walls[name] = float(ds.attrs.get("wall_time", np.nan))  # attrs: data stay deterministic
        if diverged:
            failures[name] = ds.attrs.get("failure", "")
        param_attrs[name] = {k: v for k, v in ds.attrs.items()
                             if k.startswith(("param_", "solver_", "frequency_"))}
        if study.name in EXTRAS:  # what a study beyond the paper adds per run (bearstudy.engineering)
            part = part.merge(EXTRAS[study.name](ds))
        part.attrs = {}
        parts.append(part.expand_dims({d: [case.coords[d]] for d in study.dims}))
    out = xr.combine_by_coords(parts, combine_attrs="drop_conflicts")  # keeps units, long_name
    if study.name == CAUSES:  # the config's order, not the alphabet
        out = out.sel(cause=list(study.cases))
    out = out.transpose(*study.dims, ...)
    for d in study.dims:
        out[d].attrs.update(_coord_attrs(d))
        named = FIELDS[d].named if d in FIELDS else None
        if named:  # the named values by name beside the numbers (clearance 3.25e-5 m: 'CN')
            names = {v: k for k, v in named.items()}
            labels = np.array([names.get(float(v), "") for v in out[d].values], dtype=object)
            out = out.assign_coords({f"{d}_group": (d, labels, {"long_name": f"{d} by name"})})
    common = dict(param_attrs[next(iter(study.cases))])
    for attrs in param_attrs.values():
        common = {k: v for k, v in common.items() if k in attrs and attrs[k] == v}
    out.attrs = dict(common)
    out.attrs.update({
        "title": f"bearstudy study '{study.name}': " + (" x ".join(study.dims)),
        "study": study.name, "Conventions": "CF-1.10",
        "bearstudy_version": ds.attrs.get("bearstudy_version", ""),
        "failures": json.dumps(failures), "n_cases": len(study.cases),
        "wall_time_per_case": json.dumps(walls),
        "case_params": json.dumps({n: c.params for n, c in study.cases.items()}, default=str),
    })
    if study.name == CAUSES:
        out["description"] = xr.Variable(("cause",), np.array(
            [study.cases[c].description for c in out.cause.values], dtype=object),
            {"long_name": "what the change tests"})
    return out

