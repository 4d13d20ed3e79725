"""The paper-vs-ours report (``results/report.md``) and Tables 1-3 as files: Markdown rendering
only.  Every number, rule and verdict comes from ``comparisons`` as a DataFrame; section 6 (the
ablation) from ``report_ablation``, the sections beyond the paper from ``report_engineering``."""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np
import pandas as pd
import xarray as xr

from . import comparisons as C
from . import paper, report_ablation, report_engineering, report_ensemble
from .comparisons import fmt
from .io import atomic_path
from .studies import variants_of


def md_table(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False)


def write_table(df: pd.DataFrame, csv_path: str | os.PathLike, md_path: str | os.PathLike,
                title: str = "") -> None:
    for path, text in ((csv_path, df.to_csv(index=False)),
                       (md_path, (f"# {title}\n\n" if title else "") + md_table(df) + "\n")):
        with atomic_path(path) as tmp:
            tmp.write_text(text)


def _wide(df: pd.DataFrame, index: list[str], cell, variants: list[str]) -> pd.DataFrame:
    """One row per ``index`` key, one column (or several) per variant, from a long table."""
    rows = []
    for key, group in df.groupby(index, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(index, key, strict=True))
        by_variant = group.set_index("variant")
        first = group.iloc[0]
        row.update(cell(first, None))
        for v in variants:
            row.update(cell(by_variant.loc[v], v))
        rows.append(row)
    return pd.DataFrame(rows)


def _validation(val: xr.Dataset, measured_ptp) -> list[str]:
    df = C.validation_ptp(val, measured_ptp)
    variants = variants_of(val)

    def cell(r, v):
        if v is None:
            return {"paper simulated": r["paper simulated"], "paper measured": r["paper measured"]}
        return {f"ours, {v}": fmt(r["ours"]),
                f"vs simulated, {v}": C.deviation(r["ours"], r["paper simulated"]),
                f"vs measured, {v}": C.deviation(r["ours"], r["paper measured"])}

    wide = _wide(df, ["axis", "signal"], cell, variants)
    wide.insert(0, "PTP [m s-2]", [f"{a} ({s})" for a, s in zip(wide.pop("axis"), wide.pop("signal"),
                                                               strict=True)])
    if measured_ptp is not None:
        wide["measured (config)"] = [fmt(x) for x in df.drop_duplicates("axis")["measured (config)"]]
    out = [md_table(wide) + "\n"]
    claimed = paper.VALIDATION_PTP["simulated"]
    for r in C.validation_trend(val).to_dict("records"):
        out.append(f"- Trend \"x response slightly larger than y\" (Sect 3, paper {claimed['x']} > "
                   f"{claimed['y']}), {r['variant']}: PTP_x {fmt(r['PTP x'])} vs PTP_y {fmt(r['PTP y'])}: "
                   f"**{r['verdict']}**.")
    return out


def _gravity(grav: xr.Dataset) -> list[str]:
    df = C.gravity_deterioration(grav)

    def cell(r, v):
        if v is None:
            return {"paper max deterioration [%]": r["paper max [%]"]}
        note = f"; {r['diverged runs']} diverged runs left out" if r["diverged runs"] else ""
        return {f"ours {v} [%]": f"{fmt(r['max x [%]'], 3)} at {fmt(r['at gravity [g0]'], 2)} g "
                                 f"({fmt(r['max y [%]'], 3)}){note}",
                f"vs paper, {v}": C.deviation(r["max x [%]"], r["paper max [%]"]),
                f"1 g smallest, {v}": r["1 g smallest"]}

    wide = _wide(df, ["metric"], cell, variants_of(grav))
    wide["metric"] = [m.upper() if m != "kurtosis" else "K" for m in wide["metric"]]
    return [md_table(wide) + "\n"]


def _trends(ls: xr.Dataset, table: pd.DataFrame) -> list[str]:
    def cell(r, v):
        if v is None:
            return {"the paper says": r["claim"], "direction": r["direction"]}
        return {v: f"**{r['verdict']}** ({r['evidence']})"}

    wide = _wide(table, ["claim", "kind"], cell, variants_of(ls)).drop(columns=["claim", "kind"])
    out = [md_table(wide) + "\n"]
    for r in C.slip_ranges(ls).to_dict("records"):
        out.append(f"- {r['variant']}: roller slip {fmt(r['roller min'], 3)} to {fmt(r['roller max'], 3)} %, "
                   f"cage slip {fmt(r['cage min'], 3)} to {fmt(r['cage max'], 3)} % over the grid.")
    return out


def _mass(studies: Mapping[str, xr.Dataset]) -> list[str]:
    out = []
    titles = {"mass_out": "Table 2 (outer raceway x, ax_o, against m_out)",
              "mass_in": "Table 3 (inner raceway x, ax_i, against m_in)"}
    for name, (dim, sig, printed, dec) in C.MASS_STUDIES.items():
        ds = studies[name]
        out.append(f"### {titles[name]}\n")
        out.append(md_table(C.table_mass(ds, dim, sig, printed, dec).round(4)) + "\n")
        force = C.force_amplitude(ds, dim, sig)
        for source, group in force.groupby("source", sort=False):
            values = ", ".join(fmt(f, 3) for f in group["PTP x mass [N]"])
            if source == "the paper":
                theirs = values
            else:
                out.append(f"- {source}: PTP x mass = {values} N.")
        out.append(f"- the paper: PTP x mass = {theirs} N: its PTP is almost exactly proportional to "
                   "1/mass, a force amplitude that does not depend on the mass.")
        out.append("")
    return out


def _magnitudes(val: xr.Dataset, causes: xr.Dataset | None) -> list[str]:
    ptp = C.validation_ptp(val)
    gaps = {(r["variant"], r["axis"]): r["paper/ours"] for r in ptp.to_dict("records")}
    big = {k: g for k, g in gaps.items()
           if np.isfinite(g) and (g > C.GAP_FACTOR or g < 1 / C.GAP_FACTOR)}
    if not big:
        return [f"Our Sect 3 PTP values are within a factor {C.GAP_FACTOR:g} of the paper's.\n"]
    out = ["The paper's Sect 3 PTP over ours: " + ", ".join(
        f"{v} {a}: x{fmt(g, 3)}" for (v, a), g in big.items()) + f" (more than x{C.GAP_FACTOR:g}).\n"]
    variants = variants_of(val)
    main = "consistent" if "consistent" in variants else variants[0]
    gx, gy = gaps[(main, "x")], gaps[(main, "y")]
    out.append(f"**Units.** Would a unit slip map ours ({main}) onto the paper's? One factor would have "
               f"to give x{fmt(gx, 3)} in x and x{fmt(gy, 3)} in y, within x{C.GAP_FACTOR:g} each; the "
               f"two differ by x{fmt(max(gx, gy) / min(gx, gy), 3)}, so no single factor can fit both "
               "if that exceeds 4. The candidates:\n")
    for r in C.unit_candidates(gx, gy).to_dict("records"):
        verdict = "**within x2: a candidate**" if r["candidate"] else "does not explain it"
        out.append(f"- {r['unit slip']}: x{fmt(r['factor'], 3)}: {verdict}")
    out.append("")
    if causes is not None and "cause" in causes.dims and causes.sizes["cause"]:
        out.append("**Runs of the validation case under each change** (the `causes` of config.yaml; "
                   "PTP of the pedestal acceleration, ratio = paper simulated / ours):\n")
        df = C.causes_table(causes)
        shown = {"diverged": None, "explains the gap": "**explains the gap (within x2)**",
                 "overshoots": "overshoots: larger than the paper's by more than x2",
                 "does not explain it": "does not explain it"}
        text = pd.DataFrame({
            "change": df["change"], "what it tests": df["what it tests"],
            "PTP x": df["PTP x"].map(fmt), "PTP y": df["PTP y"].map(fmt),
            "paper/ours x": df["paper/ours x"].map(lambda x: fmt(x, 3)),
            "paper/ours y": df["paper/ours y"].map(lambda x: fmt(x, 3)),
            "verdict": [shown[v] or f"diverged at t = {fmt(t, 4)} s"
                        for v, t in zip(df["verdict"], df["failure time [s]"], strict=True)]})
        out.append(md_table(text) + "\n")
    return out


def build_report(studies: Mapping[str, xr.Dataset], measured_ptp: tuple[float, float] | None = None) -> str:
    """The paper-vs-ours report as Markdown."""
    val, grav, ls = studies["validation"], studies["gravity"], studies["load_speed"]
    out: list[str] = []
    w = out.append
    w("# bearstudy against the paper\n")
    w("Every number and trend the paper states, beside ours. Deviation = (ours - paper) / paper, "
      "with the ratio ours/paper. `consistent` is the default model, `paper` the equations as "
      "printed (docs/model.md). Nothing was tuned to meet a paper number.\n")
    w(f"Runs: {val.attrs.get('solver_method', '?')} at rtol {val.attrs.get('solver_rtol', '?')}, "
      f"sampled at {float(val.attrs.get('solver_sample_rate', np.nan)):.0f} Hz (the paper's test rate). "
      f"Validation: {fmt(val.attrs.get('solver_duration', np.nan))} s simulated, the first "
      f"{fmt(val.attrs.get('solver_settle', np.nan))} s discarded; the grids: "
      f"{fmt(grav.attrs.get('solver_duration', np.nan))} s, "
      f"{fmt(grav.attrs.get('solver_settle', np.nan))} s discarded. bearstudy "
      f"{val.attrs.get('bearstudy_version', '?')}.\n")

    w("## 1. Sect 3, validation at 3000 r/min and 20 N (Fig 4)\n")
    out += _validation(val, measured_ptp)
    w("")

    w("## 2. Sect 4.1, gravity 0.2-5 g (Fig 6)\n")
    w("Deterioration = (value(g) - value(1 g)) / value(1 g), largest over the grid; pedestal x "
      "acceleration (ax_o), y in brackets. The paper says 1 g gives the smallest value of all four.\n")
    out += _gravity(grav)

    w("## 3. Sect 4.2, load x speed (Figs 7-10)\n")
    w(f"Grid: load {', '.join(f'{v:g}' for v in ls['load'].values)} N x speed "
      f"{', '.join(f'{v:g}' for v in ls['speed'].values)} r/min. Rules: \"increases\"/\"decreases\" "
      f"holds when the mean Spearman rho over the lines of the other dimension is >= {C.TREND_RHO} in "
      f"the stated direction; \"changes little\" holds when the relative range (median span over the"
      f" grid mean) is below {C.LITTLE_CHANGE}; \"more sensitive to A than B\" holds when the relative "
      f"range along A exceeds that along B. Acceleration response: PTP of ax_o.\n")
    trend_table = C.trends(ls)
    out += _trends(ls, trend_table)
    w("")

    w("## 4. Sect 4.3, mass (Tables 2 and 3, Figs 11-12)\n")
    out += _mass(studies)

    w("## 5. Conclusions 1-4\n")
    mass = {name: studies[name] for name in C.MASS_STUDIES}
    concl = C.conclusions(grav, trend_table, mass)
    concl["verdict"] = concl["verdict"].replace(C.UNDETERMINED, "undetermined (runs diverged)")
    w(md_table(concl) + "\n")

    w("## 6. Magnitudes: which printed reading produces the paper's numbers\n")
    out += report_ensemble.section(studies)  # 6.0: the ensembles and the reading chosen by fit
    out += report_ablation.readings(studies)  # 6.1-6.4: the single-run ablation's wing
    w("### 6.5 The gap at the default settings, and single changes that might explain it\n")
    out += _magnitudes(val, studies.get("causes"))

    w("## 7. Runs that diverged\n")
    fails = C.failures(studies)
    for r in fails.itertuples(index=False):
        w(f"- `{r.study}/{r.case}`: {r.failure}")
    if fails.empty:
        w("None: every run finished.")
    w("")
    out += report_engineering.sections(studies, 8)  # the studies beyond the paper, where run
    return "\n".join(out)
