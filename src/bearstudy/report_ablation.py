"""The report's section 6 (the ablation of the printed readings, issue 13): Markdown rendering
only; every number, rule and verdict comes from :mod:`bearstudy.comparisons_ablation` and the
rules of :mod:`bearstudy.ablation`."""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np
import pandas as pd
import xarray as xr

from . import ablation as A
from . import comparisons_ablation as CA
from . import paper
from .comparisons import fmt
from .settings import SolverSettings


def _md(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False)


def _solver_text(solver: Mapping[str, object]) -> str:
    """'RK4 at a fixed step of 2e-07 s' or 'dop853 at rtol 1e-07 with steps of at most 2e-06 s'."""
    s = SolverSettings(**solver)
    if s.method == "rk4":
        return f"RK4 at a fixed step of {s.h:g} s"
    return f"{s.method} at rtol {s.rtol:g} with steps of at most {s.max_step:g} s"


def describe_case(abl: xr.Dataset, case: str) -> str:
    return str(abl.description.sel(case=case).values) if "description" in abl else case


def readings(studies: Mapping[str, xr.Dataset]) -> list[str]:
    """Section 6.1-6.4: the ablation of the printed readings and its resolution check."""
    abl, res = studies.get(A.ABLATION), studies.get(A.RESOLUTION)
    if abl is None:
        return ["No ablation of the printed readings was run (the config has no `ablation` block).\n"]
    table = CA.ablation_table(abl)
    rtab = CA.resolution_table(abl, res) if res is not None and res.sizes.get("case") else None
    verdict = CA.readings_verdict(table, rtab)
    setting = json.loads(str(abl.setting.values[0]))
    out = [f"**Round 2's verdict, from single runs** (one run per setting; where a level differs, the "
           f"ensembles of 6.0 hold): {verdict['verdict']}\n"]
    out += _ablation(abl, table, setting)
    out += _mechanism(abl, table)
    out += _resolution(rtab)
    out.append("### 6.4 What it implies for Tables 2-3 and Sect 4.1\n")
    und = studies.get(A.UNDER)
    if und is None or not und.sizes.get("case"):
        out.append("Tables 2-3 and the gravity grid were not rerun under a printed reading (the config's "
                   "`ablation.under` block is absent).\n")
        return out
    return out + _under(abl, und, table, rtab, setting)


def _ablation(abl: xr.Dataset, table: pd.DataFrame, setting: Mapping[str, object]) -> list[str]:
    """6.1: the runs, the rules and one row per ablation case."""
    sim = paper.VALIDATION_PTP["simulated"]
    width = float(abl.attrs["window_length"])
    out = ["### 6.1 The ablation: each printed reading alone, in pairs, and reverted\n"]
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
        "Rules (fixed in `bearstudy.ablation` and `bearstudy.comparisons_ablation`): a window is "
        f"*within the band* when its PTP is within x{A.REACH_FACTOR:g} of the paper's simulated "
        f"{sim['x']} (x) and {sim['y']} (y) "
        f"both; a case *holds* the paper's magnitudes when it is within the band in >= {CA.HOLD_WINDOWS} "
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
    out.append(_md(shown) + "\n")
    slips = CA.inertia_slips(abl)
    if slips is not None:
        out.append(
            "- Eq 1's inertia (docs/model.md (e)), median over the windows: roller slip "
            f"{fmt(slips['consistent'][0], 3)} % and cage slip {fmt(slips['consistent'][1], 3)} "
            "% with the solid "
            f"cylinder (m r_r^2/2), {fmt(slips['only_inertia'][0], 3)} % and "
            f"{fmt(slips['only_inertia'][1], 3)} % "
            "with the paper's m r_r^2.\n")
    return out


def _mechanism(abl: xr.Dataset, table: pd.DataFrame) -> list[str]:
    """6.2: what grows in each case with an onset."""
    grown = CA.mechanisms(abl, table)
    out = ["### 6.2 Mechanism: what grows\n"]
    if not grown:
        out.append("No case rises 10x above the consistent model's level.\n")
    for case, m in grown.items():
        out.append(
            f"- `{case}`: the collective pocket coordinate (the rollers' mean angle from their "
            "pockets) has a PTP "
            f"of {fmt(m['collective pocket first [rad]'], 3)} rad in the first window; it grows at up "
            f"to {fmt(m['collective growth rate [1/s]'], 3)}/s (over {CA.HOLD_WINDOWS} windows from t = "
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
    return out


def _resolution(rtab: pd.DataFrame | None) -> list[str]:
    """6.3: the rule of the resolution check, one row per run, and the cheapest resolving run."""
    out = ["### 6.3 Resolution check: is it a converged solution?\n"]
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
        out.append(_md(rshown) + "\n")
    cheapest = CA.cheapest_resolving(rtab)
    if cheapest is not None:
        run, method, value = cheapest
        out.append(f"- Cheapest resolving run: {run} ({method}), {fmt(value, 3)} s of wall "
                   "time per simulated "
                   "second on this machine (the runs of a group differ in step size and cost; the table "
                   "gives each).\n")
    return out


def _under(abl: xr.Dataset, und: xr.Dataset, table: pd.DataFrame, rtab: pd.DataFrame | None,
           setting: Mapping[str, object]) -> list[str]:
    """6.4: the selected reading, and Tables 2-3 and the gravity grid rerun under it."""
    basis = CA.under_basis(table, rtab, und)
    base_case, status = basis["base_case"], basis["status"]
    out = [
        f"Tables 2-3 and the gravity grid, rerun under `{base_case}` "
        f"({describe_case(abl, base_case)}), selected by a fixed rule (`ablation.select_for_studies`): "
        f"{basis['why']}. Its resolution check: **{status}**"
        + ("" if status == A.CONVERGED else
           " (so every level below carries that solver dependence; the mass and gravity trends are "
           "compared, not the levels alone)")
        + ("." if basis["held"] else "; it does not hold the band for "
           f"{CA.HOLD_WINDOWS} consecutive windows.") + " Each point runs as the ablation does "
        f"({_solver_text(setting)}, {fmt(float(und.sim_duration.max()))} s); its level is the median "
        "windowed value from its own onset to the end (every window if it has no onset).\n"]
    utab = CA.under_table(abl, und)
    found = CA.under_findings(utab)
    return out + _under_mass(utab, found, base_case) + _under_gravity(utab, found, base_case)


def _under_mass(utab: pd.DataFrame, found: Mapping[str, float], base_case: str) -> list[str]:
    """6.4: Tables 2 and 3 under the selected reading, beside the paper's."""
    out = []
    for field, (name, signal, _) in CA.UNDER_PAPER.items():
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
        out.append(_md(shown) + "\n")
        out.append(f"- PTP x mass varies by x{fmt(found[f'{field} PTP x mass spread'], 3)} over the "
                   f"grid (the paper's: x{fmt(CA.paper_mass_spread(field), 3)}); PTP from the lightest "
                   f"to the heaviest: {fmt(found[f'{field} PTP change [%]'], 3)} % "
                   f"(the paper: -{fmt(CA.paper_decrease(field), 3)} %).\n")
    return out


def _under_gravity(utab: pd.DataFrame, found: Mapping[str, float], base_case: str) -> list[str]:
    """6.4: the gravity grid of Sect 4.1 under the selected reading."""
    g = utab[utab["field"] == "gravity"].sort_values("value")
    if g.empty:
        return []
    shown = pd.DataFrame({
        "gravity [g]": g["value"].map(lambda x: fmt(x, 3)),
        "onset [s]": g["onset [s]"].map(lambda x: fmt(x, 3)),
        "onset x gravity [g s]": (g["onset [s]"] * g["value"]).map(lambda x: fmt(x, 3)),
        "PTP ax_o median / max [m s-2]": [f"{fmt(a, 3)} / {fmt(b, 3)}" for a, b in
                                         zip(g["PTP median"], g["PTP max"], strict=True)],
        "RMS ax_o": g["RMS median"].map(lambda x: fmt(x, 3)),
        "PTP ay_o median": g["PTP y median"].map(lambda x: fmt(x, 3)),
        "diverged at [s]": g["diverged at [s]"].map(lambda x: fmt(x, 4))})
    return [f"**Sect 4.1 (gravity) under `{base_case}`** (signal ax_o):\n", _md(shown) + "\n",
            f"- Largest deterioration of the PTP against 1 g: "
            f"{fmt(found['gravity deterioration [%]'], 3)} % (the paper: "
            f"{paper.GRAVITY_DETERIORATION['ptp']} %).\n"]
