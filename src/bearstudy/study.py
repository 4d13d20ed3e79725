"""Study plans: the grids of the paper's Sects 3-4 as cases, one run per case, and the
aggregation of a study's runs into one Dataset with the grid as dimensions.

The workflow (``workflow/rules``) only asks this module what to run and where; every check of
the config happens here, before any job starts, with the config key in the message.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from .dataset import build_dataset
from .io import open_result
from .params import FIELDS, VARIANTS, ParameterError, Params, did_you_mean
from .settings import SOLVER_FIELDS, SolverSettings
from .simulate import SimulationError, simulate

#: The paper's studies and the grid dimensions each must have (Sects 3, 4.1, 4.2, 4.3).
STUDIES: dict[str, tuple[str, ...]] = {
    "validation": (),
    "gravity": ("gravity",),
    "load_speed": ("load", "speed"),
    "mass_out": ("m_out",),
    "mass_in": ("m_in",),
}
CAUSES = "causes"  # the validation case under named changes: what might explain a gap to the paper

#: What an aggregated study keeps of each run: the metrics and the ring accelerations (the
#: causes keep the metrics only: their runs differ in length and sampling).
SUMMARY_VARS = ("ptp", "rms", "rm", "kurtosis", "roller_slip_rate", "cage_slip_rate",
                "roller_displacement", "ax_o", "ay_o", "ax_i", "ay_i")


class ConfigError(ParameterError):
    """The workflow config is invalid; the message starts with the key."""


def value_label(value: Any) -> str:
    """A grid value as it appears in a case name: exact and short (0.2 -> '0.2', 3000.0 -> '3000')."""
    if isinstance(value, (bool, str)):
        return str(value)
    return np.format_float_positional(float(value), trim="-")


@dataclass(frozen=True)
class Case:
    """One operating point of one study: what to run and how to file it."""

    study: str
    name: str
    coords: dict[str, Any]  # its place in the study's grid (variant or cause first)
    params: dict[str, Any]  # Params.from_dict input, variant included
    solver: dict[str, Any]  # SolverSettings fields
    tolerate_divergence: bool  # a solver fault is a result (paper variant, causes), not a job failure
    description: str = ""

    def to_spec(self) -> dict[str, Any]:
        """A JSON-able dict: what the workflow passes to a job, with its keys sorted, so that
        the order of the keys in a config file does not make snakemake rerun a case."""
        return json.loads(json.dumps(asdict(self), sort_keys=True))

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any]) -> Case:
        return cls(**dict(spec))


@dataclass(frozen=True)
class Study:
    name: str
    dims: tuple[str, ...]  # 'variant' or 'cause' first, then the grid
    cases: dict[str, Case] = field(default_factory=dict)



def study_dims(name: str) -> tuple[str, ...]:
    """The dimensions of a study's aggregate: 'variant' and the paper's grid, or 'cause'."""
    return ("cause",) if name == CAUSES else ("variant", *STUDIES[name])


def _check_mapping(path: str, value: Any) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{path} = {value!r} is invalid: allowed is a mapping")
    return dict(value)


def _check_values(path: str, values: dict[str, Any]) -> None:
    """Each key known and each value in its range, the key path in the message."""
    for key, value in values.items():
        if key == "variant":
            continue
        if key not in FIELDS:
            raise ConfigError(f"{path}.{key} is unknown{did_you_mean(key, [*FIELDS, 'variant'])}")
        try:
            FIELDS[key].check(key, value)
        except ParameterError as err:
            raise ConfigError(f"{path}.{err}") from None


def _check_params(path: str, values: dict[str, Any]) -> Params:
    _check_values(path, values)
    try:
        params = Params.from_dict(values)
    except ParameterError as err:
        raise ConfigError(f"{path}: {err}") from None
    if params.speed <= 0:
        raise ConfigError(f"{path}.speed = {params.speed:g} is invalid: the studies need rotation "
                          "(the slip rates of Eqs 30 and 32 divide by the pure-rolling speed); "
                          "allowed is speed > 0")
    return params


def _check_solver(path: str, values: dict[str, Any]) -> SolverSettings:
    known = set(SOLVER_FIELDS) | {"atol"}
    for key in values:
        if key not in known:
            hint = did_you_mean(key, known) or f"; known are {', '.join(sorted(known))}"
            raise ConfigError(f"{path}.{key} is unknown{hint}")
    try:
        return SolverSettings(**values)
    except ParameterError as err:
        raise ConfigError(f"{path}: {err}") from None


def _check_grid(path: str, grid: dict[str, Any], required: tuple[str, ...]) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for key in required:
        if key not in grid:
            raise ConfigError(f"{path}.{key} is missing: this study needs the grid {list(required)}")
    for key, values in grid.items():
        if key not in required:
            raise ConfigError(f"{path}.{key} is invalid: this study's grid is {list(required) or 'empty'}")
        if not isinstance(values, (list, tuple)) or not values:
            raise ConfigError(f"{path}.{key} = {values!r} is invalid: allowed is a non-empty list")
        checked = []
        for i, v in enumerate(values):
            try:
                checked.append(FIELDS[key].check(key, v))
            except ParameterError as err:
                raise ConfigError(f"{path}.{key}[{i}]: {err}") from None
        labels = [value_label(v) for v in checked]
        dup = sorted({lab for lab in labels if labels.count(lab) > 1})
        if dup:
            raise ConfigError(f"{path}.{key} = {values!r} is invalid: the values must be unique "
                              f"({dup[0]} is given twice)")
        out[key] = checked
    return out


def plan(config: Mapping[str, Any]) -> dict[str, Study]:
    """Every study and case of a workflow config, each fully checked: a bad config raises
    ConfigError naming the key before anything runs."""
    config = dict(config)
    variants = config.get("variants", ["consistent"])
    if not isinstance(variants, list) or not variants:
        raise ConfigError(f"variants = {variants!r} is invalid: allowed is a non-empty list of "
                          + ", ".join(repr(v) for v in VARIANTS))
    for i, v in enumerate(variants):
        if v not in VARIANTS:
            raise ConfigError(f"variants[{i}] = {v!r} is invalid: allowed is one of "
                              + ", ".join(repr(v) for v in VARIANTS))
    if len(set(variants)) != len(variants):
        raise ConfigError(f"variants = {variants!r} is invalid: the values must be unique")
    common_params = _check_mapping("params", config.get("params"))
    if "variant" in common_params:
        raise ConfigError("params.variant is invalid here: list the variants under 'variants'")
    _check_values("params", common_params)
    common_solver = _check_mapping("solver", config.get("solver"))
    _check_solver("solver", common_solver)
    studies_cfg = _check_mapping("studies", config.get("studies"))
    for name in studies_cfg:
        if name not in STUDIES:
            raise ConfigError(f"studies.{name} is unknown: allowed are {', '.join(STUDIES)}")
    studies: dict[str, Study] = {}
    for name, required in STUDIES.items():
        if name not in studies_cfg:
            raise ConfigError(f"studies.{name} is missing: the paper's studies are {', '.join(STUDIES)}")
        scfg = _check_mapping(f"studies.{name}", studies_cfg[name])
        for key in scfg:
            if key not in ("base", "grid", "solver", "description"):
                raise ConfigError(f"studies.{name}.{key} is unknown: allowed are base, grid, solver, "
                                  "description")
        base = {**common_params, **_check_mapping(f"studies.{name}.base", scfg.get("base"))}
        solver = {**common_solver, **_check_mapping(f"studies.{name}.solver", scfg.get("solver"))}
        _check_solver(f"studies.{name}.solver", solver)
        grid = _check_grid(f"studies.{name}.grid", _check_mapping(f"studies.{name}.grid",
                                                                  scfg.get("grid")), required)
        study = Study(name, study_dims(name))
        points = [dict(zip(required, combo, strict=True))
                  for combo in itertools.product(*(grid[d] for d in required))]
        for variant in variants:
            for point in points:
                values = {**base, **point, "variant": variant}
                _check_params(f"studies.{name}", values)
                label = "_".join(f"{k}{value_label(v)}" for k, v in point.items()) or "base"
                case = Case(name, f"{variant}_{label}", {"variant": variant, **point}, values, solver,
                            tolerate_divergence=(variant != "consistent"))
                study.cases[case.name] = case
        studies[name] = study
    studies[CAUSES] = _plan_causes(config, common_params, common_solver, studies_cfg["validation"])
    return studies


def _plan_causes(config, common_params, common_solver, validation_cfg) -> Study:
    causes = config.get("causes") or []
    if not isinstance(causes, list):
        raise ConfigError(f"causes = {causes!r} is invalid: allowed is a list of {{name, set, solver}}")
    base = {**common_params, **_check_mapping("studies.validation.base", validation_cfg.get("base"))}
    study = Study(CAUSES, study_dims(CAUSES))
    for i, item in enumerate(causes):
        path = f"causes[{i}]"
        item = _check_mapping(path, item)
        for key in item:
            if key not in ("name", "description", "set", "solver"):
                raise ConfigError(f"{path}.{key} is unknown: allowed are name, description, set, solver")
        name = item.get("name")
        if not isinstance(name, str) or not name.replace("_", "").isalnum():
            raise ConfigError(f"{path}.name = {name!r} is invalid: allowed is a word of letters, "
                              "digits and _")
        if name in study.cases:
            raise ConfigError(f"{path}.name = {name!r} is invalid: the names must be unique")
        values = {"variant": "consistent", **base, **_check_mapping(f"{path}.set", item.get("set"))}
        _check_params(f"{path}.set", values)
        solver = {**common_solver, **_check_mapping(f"{path}.solver", item.get("solver"))}
        _check_solver(f"{path}.solver", solver)
        study.cases[name] = Case(CAUSES, name, {"cause": name}, values, solver, True,
                                 str(item.get("description", "")))
    return study


# ---------------------------------------------------------------------------- one run
def run_case(case: Case, progress: bool = False) -> xr.Dataset:
    """Simulate one case.  A solver fault raises SimulationError unless the case tolerates it
    (the paper-as-printed variant, the causes): then the result is a dataset that says when and
    how the run diverged, its metrics NaN and its time series NaN from the fault on."""
    params = Params.from_dict(case.params)
    settings = SolverSettings(**case.solver)
    try:
        ds = simulate(params, settings, progress=progress)
        ds.attrs.update(status="ok", failure="", failure_time=np.nan, failure_step=np.nan)
    except SimulationError as err:
        if not case.tolerate_divergence:
            raise
        ds = _diverged(params, settings, err)
    ds.attrs.update(study=case.study, case=case.name, case_coords=json.dumps(case.coords),
                    case_description=case.description)
    return ds


def _diverged(params: Params, settings: SolverSettings, err: SimulationError) -> xr.Dataset:
    times = settings.sample_times()
    nq = 2 * (3 * params.Z + 5)
    states = np.full((times.size, nq), np.nan)
    n_ok = 0
    if err.partial is not None:
        n_ok = err.partial[1].shape[0]
        states[:n_ok] = err.partial[1]
    stats = {"n_accepted": -1, "n_rejected": -1, "n_rhs": -1, "wall_time_integrate": np.nan}
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = build_dataset(params, settings, times, states, stats)
    for name in ("ptp", "rms", "rm", "kurtosis", "roller_slip", "roller_slip_rate", "cage_slip_rate",
                 "roller_displacement"):
        ds[name] = ds[name].where(False)  # no steady-state metric exists for a diverged run
    ds.attrs.update(status="diverged", failure=str(err), failure_time=err.t, failure_step=err.h,
                    failure_components=", ".join(err.components), samples_before_failure=n_ok)
    return ds


# ---------------------------------------------------------------------------- aggregation
def variants_of(ds: xr.Dataset) -> list[str]:
    """The model variants an aggregate holds, in its order ([] for the causes)."""
    return [str(v) for v in ds.variant.values] if "variant" in ds.dims else []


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
        diverged = ds.attrs.get("status") == "diverged"
        part["diverged"] = xr.Variable((), np.int8(diverged), {
            "long_name": "the run diverged (a solver fault)", "flag_values": np.array([0, 1], np.int8),
            "flag_meanings": "ok diverged"})
        part["failure_time"] = xr.Variable((), float(ds.attrs.get("failure_time", np.nan)), {
            "units": "s", "long_name": "simulated time of the solver fault"})
        walls[name] = float(ds.attrs.get("wall_time", np.nan))  # attrs: data stay deterministic
        if diverged:
            failures[name] = ds.attrs.get("failure", "")
        param_attrs[name] = {k: v for k, v in ds.attrs.items()
                             if k.startswith(("param_", "solver_", "frequency_"))}
        part.attrs = {}
        parts.append(part.expand_dims({d: [case.coords[d]] for d in study.dims}))
    out = xr.combine_by_coords(parts, combine_attrs="drop_conflicts")  # keeps units, long_name
    if study.name == CAUSES:  # the config's order, not the alphabet
        out = out.sel(cause=list(study.cases))
    out = out.transpose(*study.dims, ...)
    for d in study.dims:
        out[d].attrs.update(_coord_attrs(d))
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

