"""Tables 1-3 and the paper-vs-ours report (``results/report.md``) from the study datasets.

Every number the paper states (``bearstudy.paper``) is put beside ours with its deviation; every
trend gets a verdict by a rule stated in the report.  Nothing here feeds back into the model.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping

import numpy as np
import pandas as pd
import xarray as xr
from scipy import stats

from . import paper
from .io import atomic_path
from .params import FIELDS
from .studies import variants_of

GAP_FACTOR = 2.0  # a magnitude that differs from the paper's by more than this is investigated
TREND_RHO = 0.5  # |mean Spearman rho| needed for "increases" / "decreases"
LITTLE_CHANGE = 0.2  # "changes little": relative range below this


def _fmt(x: float, digits: int = 4) -> str:
    if x is None or not np.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def deviation(ours: float, theirs: float) -> str:
    """'+12.3 % (x1.12)': (ours - theirs)/theirs and the ratio ours/theirs."""
    if not (np.isfinite(ours) and np.isfinite(theirs)) or theirs == 0:
        return "n/a"
    ratio = ours / theirs
    return f"{(ratio - 1) * 100:+.1f} % (x{ratio:.3g})"


def md_table(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False)


def write_table(df: pd.DataFrame, csv_path: str | os.PathLike, md_path: str | os.PathLike,
                title: str = "") -> None:
    for path, text in ((csv_path, df.to_csv(index=False)),
                       (md_path, (f"# {title}\n\n" if title else "") + md_table(df) + "\n")):
        with atomic_path(path) as tmp:
            tmp.write_text(text)


# ---------------------------------------------------------------------------- tables
def table1(ds: xr.Dataset) -> pd.DataFrame:
    """Table 1: every parameter as used (SI), beside the paper's printed value."""
    rows = []
    for name, spec in FIELDS.items():
        key = f"param_{name}"
        if key not in ds.attrs:
            continue
        printed = paper.TABLE1.get(name)
        rows.append({"name": name, "description": spec.long_name, "value used": ds.attrs[key],
                     "unit": spec.unit,
                     "paper (Table 1)": "" if printed is None else f"{printed[0]:g} {printed[1]}".strip(),
                     "source": "Table 1" if printed else "operating point / model choice (docs/model.md)"})
    return pd.DataFrame(rows)


def table_mass(ds: xr.Dataset, dim: str, signal: str, printed: Mapping[float, tuple[float, float]],
               decrease: Mapping[str, float]) -> pd.DataFrame:
    """Tables 2 and 3: PTP and RMS of a ring's x acceleration against a mass, ours and the
    paper's, with the decrease from the lightest to the heaviest."""
    rows = []
    values = [float(v) for v in ds[dim].values]
    for v in values:
        row: dict[str, object] = {f"{dim} [kg]": f"{v:g}"}
        p = printed.get(v)
        row["PTP, the paper"] = p[0] if p else np.nan
        row["RMS, the paper"] = p[1] if p else np.nan
        for variant in variants_of(ds):
            sel = {dim: v, "variant": variant, "signal": signal}
            row[f"PTP, ours {variant}"] = float(ds.ptp.sel(sel))
            row[f"RMS, ours {variant}"] = float(ds.rms.sel(sel))
        rows.append(row)
    df = pd.DataFrame(rows)
    if len(values) >= 2:
        dec: dict[str, object] = {f"{dim} [kg]": f"decrease {values[0]:g}->{values[-1]:g} [%]"}
        both = values[0] in printed and values[-1] in printed
        dec["PTP, the paper"] = decrease["ptp"] if both else np.nan
        dec["RMS, the paper"] = decrease["rms"] if both else np.nan
        for col in df.columns[3:]:
            first, last = df[col].iloc[0], df[col].iloc[-1]
            dec[col] = (first - last) / first * 100 if first else np.nan
        df = pd.concat([df, pd.DataFrame([dec])], ignore_index=True)
    return df


# ---------------------------------------------------------------------------- analysis
def deterioration(ds: xr.Dataset, metric: str, signal: str, variant: str) -> xr.DataArray:
    """Sect 4.1: (value(g) - value(1 g)) / value(1 g) in percent, over the gravity grid."""
    da = ds[metric].sel(signal=signal, variant=variant)
    ref = da.sel(gravity=1.0) if 1.0 in ds.gravity.values else da.isel(gravity=0) * np.nan
    return (da - ref) / ref * 100.0


def spearman_along(da: xr.DataArray, along: str) -> tuple[float, float, float]:
    """Spearman rho of ``da`` against coordinate ``along``, per line of the other dimensions:
    (mean, min, max).  NaN (diverged) points are dropped; NaN when no line has 3 points."""
    others = [d for d in da.dims if d != along]
    stacked = da.stack(line=others) if others else da.expand_dims(line=[0])
    rhos = []
    x = da[along].values
    for k in range(stacked.sizes["line"]):
        y = stacked.isel(line=k).transpose(along).values
        ok = np.isfinite(y)
        if ok.sum() >= 3 and np.ptp(y[ok]) > 0:
            rhos.append(stats.spearmanr(x[ok], y[ok]).statistic)
    if not rhos:
        return (math.nan,) * 3
    return float(np.mean(rhos)), float(np.min(rhos)), float(np.max(rhos))


def relative_range(da: xr.DataArray, along: str) -> float:
    """How much ``da`` changes along one dimension: the median over the other dimensions of
    (max - min) along it, over the mean |da| of the whole grid."""
    scale = float(np.nanmean(np.abs(da.values)))
    if not np.isfinite(scale) or scale == 0:
        return math.nan
    spans = (da.max(along) - da.min(along)).values.ravel()
    spans = spans[np.isfinite(spans)]
    return float(np.median(spans) / scale) if spans.size else math.nan


def trend_verdict(da: xr.DataArray, along: str, sign: int) -> tuple[str, str]:
    """(verdict, evidence) for one trend of Sect 4.2, by the rule stated in the report."""
    if sign == 0:
        r = relative_range(da, along)
        if not np.isfinite(r):
            return "undetermined", "no finite values"
        return ("holds" if r < LITTLE_CHANGE else "does not hold"), f"relative range {r:.3g}"
    mean, lo, hi = spearman_along(da, along)
    if not np.isfinite(mean):
        return "undetermined", "fewer than 3 finite points per line"
    ok = mean * sign >= TREND_RHO
    return ("holds" if ok else "does not hold"), f"Spearman rho {mean:+.2f} (lines {lo:+.2f}..{hi:+.2f})"


def _metric(ds: xr.Dataset, metric: str, variant: str) -> xr.DataArray:
    da = ds[metric].sel(variant=variant)
    return da.sel(signal="ax_o") if "signal" in da.dims else da


# ---------------------------------------------------------------------------- report
def build_report(studies: Mapping[str, xr.Dataset], measured_ptp: tuple[float, float] | None = None) -> str:
    """The paper-vs-ours report as Markdown."""
    val, grav, ls = studies["validation"], studies["gravity"], studies["load_speed"]
    mout, minn = studies["mass_out"], studies["mass_in"]
    causes = studies.get("causes")
    variants = variants_of(val)
    out: list[str] = []
    w = out.append
    w("# bearstudy against the paper\n")
    w("Every number and trend the paper states, beside ours. Deviation = (ours - paper) / paper, "
      "with the ratio ours/paper. `consistent` is the default model, `paper` the equations as "
      "printed (docs/model.md). Nothing was tuned to meet a paper number.\n")
    w(f"Runs: {val.attrs.get('solver_method', '?')} at rtol {val.attrs.get('solver_rtol', '?')}, "
      f"sampled at {float(val.attrs.get('solver_sample_rate', np.nan)):.0f} Hz (the paper's test rate). "
      f"Validation: {_fmt(val.attrs.get('solver_duration', np.nan))} s simulated, the first "
      f"{_fmt(val.attrs.get('solver_settle', np.nan))} s discarded; the grids: "
      f"{_fmt(grav.attrs.get('solver_duration', np.nan))} s, "
      f"{_fmt(grav.attrs.get('solver_settle', np.nan))} s discarded. bearstudy "
      f"{val.attrs.get('bearstudy_version', '?')}.\n")

    # ---- Sect 3
    w("## 1. Sect 3, validation at 3000 r/min and 20 N (Fig 4)\n")
    rows = []
    gaps = {}
    for axis, sig in (("x", "ax_o"), ("y", "ay_o")):
        sim, meas = paper.VALIDATION_PTP["simulated"][axis], paper.VALIDATION_PTP["measured"][axis]
        row = {"PTP [m s-2]": f"{axis} ({sig})", "paper simulated": sim, "paper measured": meas}
        for v in variants:
            ours = float(val.ptp.sel(variant=v, signal=sig))
            row[f"ours, {v}"] = _fmt(ours)
            row[f"vs simulated, {v}"] = deviation(ours, sim)
            row[f"vs measured, {v}"] = deviation(ours, meas)
            gaps[(v, axis)] = sim / ours if ours > 0 else math.nan
        if measured_ptp is not None:
            row["measured (config)"] = _fmt(measured_ptp[0 if axis == "x" else 1])
        rows.append(row)
    w(md_table(pd.DataFrame(rows)) + "\n")
    for v in variants:
        x, y = (float(val.ptp.sel(variant=v, signal=s)) for s in ("ax_o", "ay_o"))
        verdict = "holds" if x > y else "does not hold"
        claimed = paper.VALIDATION_PTP["simulated"]
        w(f"- Trend \"x response slightly larger than y\" (Sect 3, paper {claimed['x']} > {claimed['y']}),"
          f" {v}: PTP_x {_fmt(x)} vs PTP_y {_fmt(y)}: **{verdict}**.")
    w("")

    # ---- Sect 4.1
    w("## 2. Sect 4.1, gravity 0.2-5 g (Fig 6)\n")
    w("Deterioration = (value(g) - value(1 g)) / value(1 g), largest over the grid; pedestal x "
      "acceleration (ax_o), y in brackets. The paper says 1 g gives the smallest value of all four.\n")
    rows = []
    for metric, claimed in paper.GRAVITY_DETERIORATION.items():
        row = {"metric": metric.upper() if metric != "kurtosis" else "K",
               "paper max deterioration [%]": claimed}
        for v in variants:
            dets = {s: deterioration(grav, metric, s, v) for s in ("ax_o", "ay_o")}
            dx, dy = (float(d.max()) for d in dets.values())
            at = float(dets["ax_o"].idxmax()) if np.isfinite(dx) else math.nan
            smallest = all(float(d.min()) >= -1e-9 for d in dets.values()) if np.isfinite(dx) else None
            n_div = int(grav.diverged.sel(variant=v).sum())
            if n_div:
                smallest = None
            note = f"; {n_div} diverged runs left out" if n_div else ""
            row[f"ours {v} [%]"] = f"{_fmt(dx, 3)} at {_fmt(at, 2)} g ({_fmt(dy, 3)}){note}"
            row[f"vs paper, {v}"] = deviation(dx, claimed)
            row[f"1 g smallest, {v}"] = ("undetermined" if smallest is None else
                                         ("holds" if smallest else "does not hold"))
        rows.append(row)
    w(md_table(pd.DataFrame(rows)) + "\n")

    # ---- Sect 4.2
    w("## 3. Sect 4.2, load x speed (Figs 7-10)\n")
    w(f"Grid: load {', '.join(f'{v:g}' for v in ls['load'].values)} N x speed "
      f"{', '.join(f'{v:g}' for v in ls['speed'].values)} r/min. Rules: \"increases\"/\"decreases\" "
      f"holds when the mean Spearman rho over the lines of the other dimension is >= {TREND_RHO} in "
      f"the stated direction; \"changes little\" holds when the relative range (median span over the"
      f" grid mean) is below {LITTLE_CHANGE}; \"more sensitive to A than B\" holds when the relative "
      f"range along A exceeds that along B. Acceleration response: PTP of ax_o.\n")
    rows = []
    verdicts: dict[tuple[str, str, str], str] = {}  # (variant, metric, along or 'dominance')
    for metric, along, sign, where in paper.TRENDS:
        row = {"the paper says": where,
               "direction": {1: "increases", -1: "decreases", 0: "changes little"}[sign]}
        for v in variants:
            verdict, evidence = trend_verdict(_metric(ls, metric, v), along, sign)
            verdicts[(v, metric, along)] = verdict
            row[v] = f"**{verdict}** ({evidence})"
        rows.append(row)
    for metric, strong, weak, where in paper.DOMINANCE:
        row = {"the paper says": where, "direction": f"{strong} > {weak}"}
        for v in variants:
            da = _metric(ls, metric, v)
            rs, rw = relative_range(da, strong), relative_range(da, weak)
            verdict = "undetermined" if not (np.isfinite(rs) and np.isfinite(rw)) else (
                "holds" if rs > rw else "does not hold")
            verdicts[(v, metric, "dominance")] = verdict
            row[v] = f"**{verdict}** (range along {strong} {_fmt(rs, 3)}, along {weak} {_fmt(rw, 3)})"
        rows.append(row)
    w(md_table(pd.DataFrame(rows)) + "\n")
    for v in variants:
        rs = _metric(ls, "roller_slip_rate", v)
        cs = _metric(ls, "cage_slip_rate", v)
        w(f"- {v}: roller slip {_fmt(float(rs.min()), 3)} to {_fmt(float(rs.max()), 3)} %, cage slip "
          f"{_fmt(float(cs.min()), 3)} to {_fmt(float(cs.max()), 3)} % over the grid.")
    w("")

    # ---- Sect 4.3
    w("## 4. Sect 4.3, mass (Tables 2 and 3, Figs 11-12)\n")
    mass_tables = {}
    for name, ds, dim, sig, printed, dec in (
            ("Table 2 (outer raceway x, ax_o, against m_out)", mout, "m_out", "ax_o", paper.TABLE2,
             paper.TABLE2_DECREASE),
            ("Table 3 (inner raceway x, ax_i, against m_in)", minn, "m_in", "ax_i", paper.TABLE3,
             paper.TABLE3_DECREASE)):
        df = table_mass(ds, dim, sig, printed, dec)
        mass_tables[dim] = (ds, sig, printed)
        w(f"### {name}\n")
        w(md_table(df.round(4)) + "\n")
        for v in variants_of(ds):
            force = [float(ds.ptp.sel({dim: m, "variant": v, "signal": sig})) * float(m)
                     for m in ds[dim].values]
            w(f"- {v}: PTP x mass = {', '.join(_fmt(f, 3) for f in force)} N.")
        w(f"- the paper: PTP x mass = {', '.join(_fmt(p[0] * m, 3) for m, p in printed.items())} N: "
          "its PTP is almost exactly proportional to 1/mass, a force amplitude that does not depend "
          "on the mass.")
        w("")

    # ---- conclusions
    w("## 5. Conclusions 1-4\n")
    rows = []
    for v in variants:
        dets = [float(deterioration(grav, m, "ax_o", v).min()) for m in paper.GRAVITY_DETERIORATION]
        c1 = (None if int(grav.diverged.sel(variant=v).sum()) else
              all(np.isfinite(dets)) and min(dets) >= -1e-9)
        c2 = all(verdicts[(v, m, k)] == "holds" for m in ("roller_slip_rate", "cage_slip_rate")
                 for k in ("speed", "dominance"))
        c3 = all(verdicts[(v, m, k)] == "holds" for m, k in (("ptp", "speed"), ("ptp", "load"),
                                                            ("roller_displacement", "dominance")))
        c4 = True
        for ds, sig, _ in mass_tables.values():
            vals = ds.ptp.sel(variant=v, signal=sig).values
            c4 = c4 and bool(np.all(np.isfinite(vals)) and np.all(np.diff(vals) < 0))
        for text, ok in (
                ("1: both weightless and overweight deteriorate the response (1 g smallest)", c1),
                ("2: roller and cage slip more sensitive to speed than load, positively correlated "
                 "with speed", c2),
                ("3: speed and load strongly affect the acceleration; displacement more by load", c3),
                ("4: more m_out and m_in suppress the vibration", c4)):
            verdict = "undetermined (runs diverged)" if ok is None else ("holds" if ok else "does not hold")
            rows.append({"conclusion": text, "variant": v, "verdict": verdict})
    w(md_table(pd.DataFrame(rows)) + "\n")

    # ---- magnitudes
    w("## 6. Magnitudes: the gap to the paper and what might explain it\n")
    big = {k: g for k, g in gaps.items() if np.isfinite(g) and (g > GAP_FACTOR or g < 1 / GAP_FACTOR)}
    if not big:
        w(f"Our Sect 3 PTP values are within a factor {GAP_FACTOR:g} of the paper's.\n")
    else:
        w("The paper's Sect 3 PTP over ours: " + ", ".join(
            f"{v} {a}: x{_fmt(g, 3)}" for (v, a), g in big.items()) + f" (more than x{GAP_FACTOR:g}).\n")
        main = "consistent" if "consistent" in variants else variants[0]
        gx, gy = gaps[(main, "x")], gaps[(main, "y")]
        w(f"**Units.** Would a unit slip map ours ({main}) onto the paper's? One factor would have to "
          f"give x{_fmt(gx, 3)} in x and x{_fmt(gy, 3)} in y, within x{GAP_FACTOR:g} each; the two "
          f"differ by x{_fmt(max(gx, gy) / min(gx, gy), 3)}, so no single factor can fit both "
          "if that exceeds 4. The candidates:\n")
        factors = {"mm s-2 read as m s-2": 1000.0, "g read as m s-2": 9.8, "m s-2 read as g": 1 / 9.8,
                   "rad/s vs Hz in a second derivative, (2 pi)^2": (2 * math.pi) ** 2,
                   "rad/s vs Hz, 2 pi": 2 * math.pi, "r/min vs r/s in the load phase, 60": 60.0}
        for name, f in factors.items():
            close = all(abs(math.log(g / f)) < math.log(GAP_FACTOR) for g in (gx, gy))
            w(f"- {name}: x{_fmt(f, 3)}: {'**within x2: a candidate**' if close else 'does not explain it'}")
        w("")
        if causes is not None and "cause" in causes.dims and causes.sizes["cause"]:
            w("**Runs of the validation case under each change** (the `causes` of config.yaml; "
              "PTP of the pedestal acceleration, ratio = paper simulated / ours):\n")
            rows = []
            for c in causes.cause.values:
                run = causes.sel(cause=c)
                diverged = bool(run.diverged)
                px, py = float(run.ptp.sel(signal="ax_o")), float(run.ptp.sel(signal="ay_o"))
                rx = paper.VALIDATION_PTP["simulated"]["x"] / px if px > 0 else math.nan
                ry = paper.VALIDATION_PTP["simulated"]["y"] / py if py > 0 else math.nan
                if diverged:
                    verdict = f"diverged at t = {_fmt(float(run.failure_time), 4)} s"
                elif max(abs(math.log(rx)), abs(math.log(ry))) < math.log(GAP_FACTOR):
                    verdict = "**explains the gap (within x2)**"
                elif px > paper.VALIDATION_PTP["simulated"]["x"] * GAP_FACTOR:
                    verdict = "overshoots: larger than the paper's by more than x2"
                else:
                    verdict = "does not explain it"
                rows.append({"change": str(c), "what it tests": str(run["description"].values),
                             "PTP x": _fmt(px), "PTP y": _fmt(py), "paper/ours x": _fmt(rx, 3),
                             "paper/ours y": _fmt(ry, 3), "verdict": verdict})
            w(md_table(pd.DataFrame(rows)) + "\n")

    # ---- divergence
    w("## 7. Runs that diverged\n")
    any_div = False
    for name, ds in studies.items():
        failures = json.loads(ds.attrs.get("failures", "{}"))
        for case, msg in failures.items():
            any_div = True
            w(f"- `{name}/{case}`: {msg}")
    if not any_div:
        w("None: every run finished.")
    w("")
    return "\n".join(out)
