"""The paper-vs-ours report (``results/report.md``) and Tables 1-3 as files: Markdown rendering
only.  Every number, rule and verdict comes from ``comparisons`` as a DataFrame."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping

import numpy as np
import pandas as pd
import xarray as xr

from . import comparisons as C
from . import paper, report_engineering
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


def _solver_text(solver: Mapping[str, object]) -> str:
    """'RK4 at a fixed step of 2e-07 s' or 'dop853 at rtol 1e-07 with steps of at most 2e-06 s'."""
    from .settings import SolverSettings

    s = SolverSettings(**solver)
    if s.method == "rk4":
        return f"RK4 at a fixed step of {s.h:g} s"
    return f"{s.method} at rtol {s.rtol:g} with steps of at most {s.max_step:g} s"


def _readings(studies: Mapping[str, xr.Dataset]) -> list[str]:
    """Section 6.1-6.4: the ablation of the printed readings and its resolution check."""
    from . import ablation as A

    abl, res = studies.get(A.ABLATION), studies.get(A.RESOLUTION)
    if abl is None:
        return ["No ablation of the printed readings was run (the config has no `ablation` block).\n"]
    table = C.ablation_table(abl)
    rtab = C.resolution_table(abl, res) if res is not None and res.sizes.get("case") else None
    verdict = C.readings_verdict(table, rtab)
    sim = paper.VALIDATION_PTP["simulated"]
    setting = json.loads(str(abl.setting.values[0]))
    width = float(abl.attrs["window_length"])
    out = [f"**Verdict.** {verdict['verdict']}\n"]
    out.append("### 6.1 The ablation: each printed reading alone, in pairs, and reverted\n")
    excluded = json.loads(abl.attrs.get("excluded", "{}"))
    out.append(
        f"The validation case (3000 r/min, 20 N, 1 g) with each printed reading alone on the consistent "
        f"model, every pair of them, and the paper variant with each reverted: {abl.sizes['case']} runs of "
        f"{fmt(float(abl.sim_duration.max()))} s, {_solver_text(setting)} (it resolves "
        "the 124.6 kHz collective pocket mode and the 96-153 kHz contact modes, which the "
        "default step damps: "
        "docs/model.md), PTP/RMS/kurtosis of ax_o and ay_o in "
        f"{width:g} s windows (`results/ablation.zarr`, figure `ablation_ptp.png`). Left out: "
        + "; ".join(f"`{k}` ({v})" for k, v in excluded.items()) + ".\n")
    out.append(
        f"Rules (fixed in `bearstudy.ablation` and `bearstudy.comparisons`): a window is *within the band* "
        f"when its PTP is within x{A.REACH_FACTOR:g} of the paper's simulated {sim['x']} (x) and "
        f"{sim['y']} (y) "
        f"both; a case *holds* the paper's magnitudes when it is within the band in >= {C.HOLD_WINDOWS} "
        "consecutive windows, and *passes through* them with fewer; the *onset* is the first "
        "window whose PTP "
        f"exceeds {A.ONSET_RISE:g}x the consistent model's median windowed PTP (x or y).\n")
    shown = pd.DataFrame({
        "case": table["case"], "printed readings": table["readings"],
        "PTP x first / median / max [m s-2]": [f"{fmt(a, 3)} / {fmt(b, 3)} / {fmt(c, 3)}" for a, b, c in
                                                zip(table["PTP x first"], table["PTP x median"],
                                                    table["PTP x max"], strict=True)],
        "PTP y max": table["PTP y max"].map(lambda x: fmt(x, 3)),
        "max at [s]": table["max at [s]"].map(lambda x: fmt(x, 3)),
        "windows within x2": table["windows within x2"],
        "onset [s]": table["onset [s]"].map(lambda x: fmt(x, 3)),
        "roller slip at end [%]": table["roller slip last [%]"].map(lambda x: fmt(x, 3)),
        "backward spin max [%]": table["backward spin max [%]"].map(lambda x: fmt(x, 3)),
        "verdict": [v if not np.isfinite(t) else f"{v}; diverged at t = {fmt(t, 4)} s"
                    for v, t in zip(table["verdict"], table["diverged at [s]"], strict=True)]})
    out.append(md_table(shown) + "\n")
    if {"consistent", "only_inertia"} <= set(map(str, abl.case.values)):
        slips = {c: (float(abl.roller_slip_rate.sel(case=c).median()),
                     float(abl.cage_slip_rate.sel(case=c).median()))
                 for c in ("consistent", "only_inertia")}
        out.append(
            "- Eq 1's inertia (docs/model.md (e)), median over the windows: roller slip "
            f"{fmt(slips['consistent'][0], 3)} % and cage slip {fmt(slips['consistent'][1], 3)} "
            "% with the solid "
            f"cylinder (m r_r^2/2), {fmt(slips['only_inertia'][0], 3)} % and "
            f"{fmt(slips['only_inertia'][1], 3)} % "
            "with the paper's m r_r^2.\n")
    grown = table[np.isfinite(table["onset [s]"])]
    out.append("### 6.2 Mechanism: what grows\n")
    if grown.empty:
        out.append("No case rises 10x above the consistent model's level.\n")
    for case in grown["case"]:
        m = C.mechanism(abl, case)
        out.append(
            f"- `{case}`: the collective pocket coordinate (the rollers' mean angle from their "
            "pockets) has a PTP "
            f"of {fmt(m['collective pocket first [rad]'], 3)} rad in the first window; it grows at up "
            f"to {fmt(m['collective growth rate [1/s]'], 3)}/s (over {C.HOLD_WINDOWS} windows from t = "
            f"{fmt(m['fastest growth from [s]'], 3)} s), to {fmt(m['collective pocket max [rad]'], 3)} rad "
            "at most; the single-roller pocket PTP goes from "
            f"{fmt(m['single pocket first [rad]'], 3)} to {fmt(m['single pocket max [rad]'], 3)} "
            "rad, at up to "
            f"{fmt(m['single growth rate [1/s]'], 3)}/s (from t = "
            f"{fmt(m['single fastest growth from [s]'], 3)} s); "
            f"the PTP passes 10x the consistent level at t = {fmt(m['onset [s]'], 3)} s; rollers "
            "spin backwards "
            f"(> 1 % of samples) from t = {fmt(m['backward spin from [s]'], 3)} s, and the fixed-sign pocket "
            "friction of Eqs 1, 7, 10 feeds energy in from t = "
            f"{fmt(m['friction feeds energy from [s]'], 3)} s; "
            f"roller slip {fmt(m['roller slip last [%]'], 3)} % in the last window.")
    out.append("")
    out.append("### 6.3 Resolution check: is it a converged solution?\n")
    out.append(
        "Every case within the band (or, if none is, the closest) is run again at 10x and 100x tighter "
        "tolerance (`SolverSettings.tighter`) and with a second method; the ode45-like setting (DP5(4), rtol "
        "1e-3, atol 1e-6 on every group) is run with its own tighter tolerances beside the "
        "resolved run. A run "
        f"agrees with its group's first run when the onsets are both absent or differ by at most "
        f"max({A.AGREE:.0%}, one window), and the median windowed PTP and RMS after the onset (x and y) "
        f"differ by at most {A.AGREE:.0%}; a group is *converged* when every run agrees, "
        "*solver-dependent* when "
        "one does not, *no result* when a run diverged.\n")
    if rtab is None:
        out.append("No resolution run.\n")
    else:
        rshown = pd.DataFrame({
            "group": rtab["group"], "run": rtab["setting"], "method": rtab["method"],
            "onset [s]": rtab["onset [s]"].map(lambda x: fmt(x, 3)),
            "PTP x / y after onset": [f"{fmt(a, 3)} / {fmt(b, 3)}" for a, b in
                                      zip(rtab["PTP x after onset"], rtab["PTP y after onset"], strict=True)],
            "RMS x after onset": rtab["RMS x after onset"].map(lambda x: fmt(x, 3)),
            "dPTP / dRMS": [f"{fmt(100 * a, 3)} % / {fmt(100 * b, 3)} %" for a, b in
                            zip(rtab["dPTP"], rtab["dRMS"], strict=True)],
            "agrees": rtab["agrees"].map({True: "yes", False: "**no**"}),
            "compared to [s]": rtab["compared up to [s]"].map(lambda x: fmt(x, 3)),
            "wall per simulated s": rtab["wall per simulated s"].map(lambda x: fmt(x, 3)),
            "verdict": rtab["verdict"]})
        out.append(md_table(rshown) + "\n")
    if rtab is not None:
        runs = rtab[~rtab["group"].str.endswith("__ode45")]
        if not runs.empty:
            cost = runs.groupby(["method", "setting"], sort=False)["wall per simulated s"].mean()
            (method, run), value = cost.idxmin(), cost.min()
            out.append(f"- Cheapest resolving run: {run} ({method}), {fmt(value, 3)} s of wall "
                       "time per simulated "
                       "second on this machine (the runs of a group differ in step size and cost; the table "
                       "gives each).\n")
    out.append("### 6.4 What it implies for Tables 2-3 and Sect 4.1\n")
    und = studies.get(A.UNDER)
    if und is None or not und.sizes.get("case"):
        out.append("Tables 2-3 and the gravity grid were not rerun under a printed reading (the config's "
                   "`ablation.under` block is absent).\n")
        return out
    base_case, why = str(und.base_case.values[0]), str(und.why.values[0])
    groups = {} if rtab is None else rtab.groupby("group")["verdict"].first().to_dict()
    status = groups.get(base_case, "no resolution run")
    held = base_case in set(table.loc[table["verdict"] == "holds the paper's magnitudes", "case"])
    out.append(
        f"Tables 2-3 and the gravity grid, rerun under `{base_case}` "
        f"({describe_case(abl, base_case)}), selected by a fixed rule (`ablation.select_for_studies`): "
        f"{why}. Its resolution check: **{status}**"
        + ("" if status == A.CONVERGED else
           " (so every level below carries that solver dependence; the mass and gravity trends are "
           "compared, not the levels alone)")
        + ("." if held else "; it does not hold the band for "
           f"{C.HOLD_WINDOWS} consecutive windows.") + " Each point runs as the ablation does "
        f"({_solver_text(setting)}, {fmt(float(und.sim_duration.max()))} s); its level is the median "
        "windowed value from its own onset to the end (every window if it has no onset).\n")
    utab = C.under_table(abl, und)
    found = C.under_findings(utab)
    for field, (name, signal, _) in C.UNDER_PAPER.items():
        g = utab[utab["field"] == field].sort_values("value")
        if g.empty:
            continue
        shown = pd.DataFrame({
            f"{field} [kg]": g["value"].map(lambda x: fmt(x, 3)),
            "onset [s]": g["onset [s]"].map(lambda x: fmt(x, 3)),
            f"PTP {signal} median / max [m s-2]": [f"{fmt(a, 3)} / {fmt(b, 3)}" for a, b in
                                                  zip(g["PTP median"], g["PTP max"], strict=True)],
            f"RMS {signal}": g["RMS median"].map(lambda x: fmt(x, 3)),
            "PTP x mass [N]": g["PTP x mass [N]"].map(lambda x: fmt(x, 3)),
            f"paper ({name}) PTP / RMS": [f"{fmt(a, 4)} / {fmt(b, 3)}" for a, b in
                                          zip(g["paper PTP"], g["paper RMS"], strict=True)],
            "paper PTP x mass [N]": g["paper PTP x mass [N]"].map(lambda x: fmt(x, 4))})
        out.append(f"**{name} under `{base_case}`** (signal {signal}):\n")
        out.append(md_table(shown) + "\n")
        out.append(f"- PTP x mass varies by x{fmt(found[f'{field} PTP x mass spread'], 3)} over the "
                   f"grid (the paper's: x{fmt(_paper_mass_spread(field), 3)}); PTP from the lightest "
                   f"to the heaviest: {fmt(found[f'{field} PTP change [%]'], 3)} % "
                   f"(the paper: -{fmt(_paper_decrease(field), 3)} %).\n")
    g = utab[utab["field"] == "gravity"].sort_values("value")
    if not g.empty:
        shown = pd.DataFrame({
            "gravity [g]": g["value"].map(lambda x: fmt(x, 3)),
            "onset [s]": g["onset [s]"].map(lambda x: fmt(x, 3)),
            "onset x gravity [g s]": (g["onset [s]"] * g["value"]).map(lambda x: fmt(x, 3)),
            "PTP ax_o median / max [m s-2]": [f"{fmt(a, 3)} / {fmt(b, 3)}" for a, b in
                                             zip(g["PTP median"], g["PTP max"], strict=True)],
            "RMS ax_o": g["RMS median"].map(lambda x: fmt(x, 3)),
            "PTP ay_o median": g["PTP y median"].map(lambda x: fmt(x, 3)),
            "diverged at [s]": g["diverged at [s]"].map(lambda x: fmt(x, 4))})
        out.append(f"**Sect 4.1 (gravity) under `{base_case}`** (signal ax_o):\n")
        out.append(md_table(shown) + "\n")
        out.append(f"- Largest deterioration of the PTP against 1 g: "
                   f"{fmt(found['gravity deterioration [%]'], 3)} % (the paper: "
                   f"{paper.GRAVITY_DETERIORATION['ptp']} %).\n")
    return out


def describe_case(abl: xr.Dataset, case: str) -> str:
    return str(abl.description.sel(case=case).values) if "description" in abl else case


def _paper_mass_spread(field: str) -> float:
    pm = [m * v[0] for m, v in C.UNDER_PAPER[field][2].items()]
    return max(pm) / min(pm)


def _paper_decrease(field: str) -> float:
    return {"m_out": paper.TABLE2_DECREASE, "m_in": paper.TABLE3_DECREASE}[field]["ptp"]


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
    out += _readings(studies)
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
