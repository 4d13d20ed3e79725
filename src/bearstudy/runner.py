"""One case of a study plan -> one run's Dataset, with a tolerated failure recorded as data."""

from __future__ import annotations

import json
from collections.abc import Callable

import numpy as np
import xarray as xr

from .dataset import diverged_dataset
from .equilibrium import EquilibriumError
from .params import Params
from .plans import Case
from .settings import SolverSettings
from .simulate import SimulationError, simulate


def run_case(case: Case, progress: bool = False, report: Callable[[float], None] | None = None) -> xr.Dataset:
    """Simulate one case.  A solver fault raises SimulationError, and a start state that cannot
    be found EquilibriumError, unless the case tolerates failures (the paper-as-printed variant,
    the causes): then the result is a dataset that says when and how the run failed, its metrics
    NaN and its time series NaN from the fault on."""
    params = Params.from_dict(case.params)
    settings = SolverSettings(**case.solver)
    try:
        ds = simulate(params, settings, progress=progress, report=report)
        ds.attrs.update(status="ok", failure="", failure_time=np.nan, failure_step=np.nan)
    except SimulationError as err:
        if not case.tolerate_divergence:
            raise
        ds = diverged_dataset(params, settings, err)
    except EquilibriumError as err:
        if not case.tolerate_divergence:
            raise
        fault = SimulationError(f"no equilibrium start: {err}", 0.0, np.nan, [])
        ds = diverged_dataset(params, settings, fault)
        ds.attrs["status"] = "failed"
    ds.attrs.update(study=case.study, case=case.name, case_coords=json.dumps(case.coords),
                    case_description=case.description)
    return ds
