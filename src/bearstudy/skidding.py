"""The ``skidding`` study (issue 19): the lubricated N205 over radial load x shaft speed x oil
temperature.  What each run adds to the aggregate, and the trend rules of its report section
(pandas DataFrames; ``report_engineering`` renders them).

Per run: the minimum film and Lambda on the most loaded contact, the roller slip inside and
outside the load zone, the traction and drag power (``ehl.lubricated_variables``).

**Trend rule** (the report's rule for every trend, ``comparisons.trend_verdict``): along one
dimension (speed, load, oil temperature), Spearman's rank correlation rho of the slip over each
line of the other dimensions; the trend *holds* when the mean rho over the lines has the
published sign and |mean rho| >= ``comparisons.TREND_RHO``.  ``trends`` also gives every line's
rho, so that the report can say where a trend holds and where not.

Light on purpose (no Numba): ``aggregate`` and ``report`` import it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr
from scipy.stats import spearmanr

from .comparisons import TREND_RHO  # noqa: F401  (the rule the report states)

SKIDDING = "skidding"
#: the per-run scalars the aggregate keeps (ehl.lubricated_variables)
RUN_VARS = ("film_min_loaded", "lambda_loaded", "roller_slip_in_zone", "roller_slip_out_zone",
            "traction_power", "drag_power")
SLIPS = ("cage_slip_rate", "roller_slip_in_zone", "roller_slip_out_zone")
#: the published trends (sign of d slip / d x) with their sources
PUBLISHED = {
    "speed": (+1, "rises with speed: Harris 1966 (ASLE Trans. 9), Poplawski 1972 (J. Lubr. Technol. 94), "
                  "Guo & Keller 2020 (Tribol. Int.)"),
    "load": (-1, "falls with load: Harris 1966, Poplawski 1972, Guo & Keller 2020"),
    "oil_temperature": (-1, "falls as the oil warms: Guo & Keller 2020 (60 % cage, 80 % unloaded-roller "
                            "slip at low load and cold oil)"),
}


def skidding_run(run: xr.Dataset) -> xr.Dataset:
    """The scalars of one lubricated run that the study keeps, and ``run_valid``: 0 where the run
    fails a bound of the validity envelope (``validity = 'invalid'``, docs/model.md), else 1."""
    out = run[[v for v in RUN_VARS if v in run]].load()
    validity = run.attrs.get("validity", str(run["validity"].values) if "validity" in run else None)
    if validity is not None:
        valid = float(validity != "invalid")
        out["run_valid"] = xr.Variable((), valid, {"units": "1", "long_name": (
            "1 where the run stays inside the model's validity envelope, 0 where a bound fails")})
    return out


def invalid_cases(ds: xr.Dataset) -> list[dict[str, float]]:
    """The grid points whose run fails a validity bound (``run_valid`` = 0)."""
    if "run_valid" not in ds:
        return []
    da = ds["run_valid"].sel(variant=_variant(ds)) if "variant" in ds["run_valid"].dims else ds["run_valid"]
    bad = da.where(da == 0).to_dataframe().dropna()
    return [dict(zip(bad.index.names, map(float, k), strict=True)) for k in bad.index]


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rho of y against x over the finite points (NaN with fewer than 3)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(y[ok]) == 0:
        return float("nan")
    return float(spearmanr(x[ok], y[ok]).statistic)


def _variant(ds: xr.Dataset) -> str:
    return str(ds.variant.values[0]) if "variant" in ds.dims else ""


def trends(ds: xr.Dataset, metric: str = "cage_slip_rate") -> pd.DataFrame:
    """One row per slice: the dimension, the fixed values, rho, the published sign, the verdict."""
    da = ds[metric].sel(variant=_variant(ds)) if "variant" in ds[metric].dims else ds[metric]
    rows = []
    dims = [d for d in ("speed", "load", "oil_temperature") if d in da.dims and da.sizes[d] >= 3]
    for dim in dims:
        others = [d for d in da.dims if d != dim]
        stacked = da.stack(_slice=others) if others else da.expand_dims(_slice=[0])
        for k in range(stacked.sizes["_slice"]):
            line = stacked.isel(_slice=k)
            fixed = {d: float(line[d]) for d in others}
            rho = spearman(da[dim].values, line.values)
            sign, _ = PUBLISHED[dim]
            rows.append({"metric": metric, "against": dim, **fixed, "rho": rho, "published sign": sign,
                         "min [%]": float(np.nanmin(line)), "max [%]": float(np.nanmax(line))})
    return pd.DataFrame(rows)


def line_rhos(ds: xr.Dataset, metric: str, dim: str, by: str) -> dict[float, float]:
    """The mean Spearman rho of ``metric`` against ``dim`` at each value of ``by`` (over the lines
    of the third dimension): where along ``by`` a trend holds and where not."""
    t = trends(ds, metric)
    if t.empty or by not in t:  # fewer than 3 values along every dimension (the tiny config)
        return {}
    t = t[t["against"] == dim]
    if t.empty:
        return {}
    return {float(k): float(v) for k, v in t.groupby(by)["rho"].mean().items()}


def summary(ds: xr.Dataset) -> pd.DataFrame:
    """Each slip against each dimension by the report's rule, beside the published trend."""
    from .comparisons import trend_verdict

    rows = []
    for metric in SLIPS:
        da = ds[metric].sel(variant=_variant(ds)) if "variant" in ds[metric].dims else ds[metric]
        for dim, (sign, source) in PUBLISHED.items():
            if da.sizes.get(dim, 0) < 3:
                verdict, evidence = "undetermined", f"fewer than 3 values of {dim}"
            else:
                verdict, evidence = trend_verdict(da, dim, sign)
            rows.append({"slip": metric, "against": dim, "published": source, "verdict": verdict,
                         "evidence": evidence})
    return pd.DataFrame(rows)


def headline(ds: xr.Dataset) -> dict[str, float]:
    """The closing numbers of issue 19: rho of cage slip against speed at the lightest load and
    against load at the highest speed (both at the middle oil temperature of the grid)."""
    da = ds["cage_slip_rate"].sel(variant=_variant(ds)) if "variant" in ds.dims else ds["cage_slip_rate"]
    temps = da["oil_temperature"].values
    T = float(temps[len(temps) // 2])
    sub = da.sel(oil_temperature=T)
    light, fast = float(da["load"].min()), float(da["speed"].max())
    return {"oil_temperature": T, "lightest_load": light, "highest_speed": fast,
            "rho_speed": spearman(da["speed"].values, sub.sel(load=light).values),
            "rho_load": spearman(da["load"].values, sub.sel(speed=fast).values)}
