"""Report section 6.0 (issue 20): the level of the Eq 5 regime from the ensembles, its resolution
judged by bands, the reading chosen by fit, and Tables 2-3 and Sect 4.1 under every holding case,
beside the paper's numbers (the rules: ``bearstudy.fit``, docs/reproduction.md)."""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from . import fit as F
from . import paper
from .comparisons import fmt
from .ensemble import ENSEMBLE, ENSEMBLE_UNDER

MASS = {"m_out": ("Table 2", paper.TABLE2, paper.TABLE2_DECREASE["ptp"]),
        "m_in": ("Table 3", paper.TABLE3, paper.TABLE3_DECREASE["ptp"])}


def _md(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False)


def spans(ds: xr.Dataset) -> dict[str, tuple[float, float]]:
    """fit.SPANS that start within the run, and the claim span."""
    end = float(ds.window.values[-1]) + float(ds.attrs.get("window_length", 0.1))
    a, b = F.claim_span(ds)
    out = {k: v for k, v in F.SPANS.items() if v[0] < end - 1e-12}
    out.setdefault(f"{a:g}-{b:g} s", (a, b))
    return out


def band_text(b: Sequence[float], digits: int = 3) -> str:
    m, lo, hi = b
    return "-" if not math.isfinite(m) else f"{fmt(m, digits)} [{fmt(lo, digits)}-{fmt(hi, digits)}]"


def _setting_text(ds: xr.Dataset, label: str) -> str:
    s = json.loads(str(ds.setting.sel(case=label).values)) if "setting" in ds.coords else {}
    if s.get("method") == "rk4":
        return f"RK4 h = {s.get('h', math.nan) * 1e6:g} us"
    cap = f", max_step {s['max_step'] * 1e6:g} us" if s.get("max_step") else ""
    return f"{s.get('method', '?')} rtol {s.get('rtol', '?')}{cap}"


# ------------------------------------------------------------------ trends with bands
def ratio_band(num: Sequence[float], den: Sequence[float]) -> tuple[float, float, float]:
    """(num - den) / den in %: at the medians, and its widest range over the two 10-90 % bands."""
    (mn, ln, hn), (md, ld, hd) = num, den
    with np.errstate(all="ignore"):
        return (100 * (mn - md) / md, 100 * (ln - hd) / hd, 100 * (hn - ld) / ld)


def mass_decrease(levels: Mapping[str, Sequence[float]], field: str) -> tuple[float, float, float]:
    """PTP change from 5 to 15 kg [%] of a Table's grid, with its band (NaN without the points)."""
    table = MASS[field][0].lower().replace(" ", "")
    lo, hi = levels.get(f"{table} ptp 5"), levels.get(f"{table} ptp 15")
    return (math.nan,) * 3 if lo is None or hi is None else ratio_band(hi, lo)


def gravity_levels(under: xr.Dataset | None, base: str, span: Sequence[float],
                   ens: xr.Dataset | None = None) -> dict[float, tuple]:
    """The gravity grid's PTP ax_o level bands under one holding case.  A grid without 1 g (the
    config's [0.2, 5]) takes its 1 g level from the main ensemble (``ens``) at the grid's own
    setting: the same operating point (the ensemble's base is at 1 g), solver and seed."""
    if under is None or "field" not in under.coords:
        return {}
    out = {}
    for c, b in zip(under.case.values, F._base_of(under), strict=True):
        if b == base and str(under.field.sel(case=c).values) == "gravity":
            out[float(under.value.sel(case=c))] = F.pooled_level(under, [str(c)], "ptp", "ax_o", span)
    if out and not any(math.isclose(g, 1.0) for g in out) and ens is not None:
        one = _one_g_labels(under, ens, base)
        if one:
            out[1.0] = F.pooled_level(ens, one, "ptp", "ax_o", span)
    return out


def _one_g_labels(under: xr.Dataset, ens: xr.Dataset, base: str) -> list[str]:
    """The main ensemble's cases of ``base`` at 1 g and at the under-grid's setting."""
    if "setting_name" not in under.coords or "setting_name" not in ens.coords:
        return []
    params = json.loads(ens.attrs.get("case_params", "{}"))
    names = {str(v) for v in under.setting_name.values}
    return [c for c in F.case_labels(ens, base)
            if str(ens.setting_name.sel(case=c).values) in names
            and math.isclose(float(params.get(c, {}).get("gravity", math.nan)), 1.0)]


def gravity_deterioration(levels: Mapping[float, Sequence[float]]) -> tuple[float, float, float]:
    """Sect 4.1's measure: the largest (level(g) - level(1 g)) / level(1 g) [%] over the grid,
    at the medians and its band (each end the largest of the ends); NaN without 1 g."""
    one = next((v for g, v in levels.items() if math.isclose(g, 1.0)), None)
    rest = [v for g, v in levels.items() if not math.isclose(g, 1.0)]
    if one is None or not rest:
        return (math.nan,) * 3
    r = np.array([ratio_band(v, one) for v in rest])
    with np.errstate(all="ignore"):
        return tuple(float(np.nanmax(r[:, i])) if np.isfinite(r[:, i]).any() else math.nan
                     for i in range(3))  # type: ignore[return-value]


def holds(b: Sequence[float], number: float) -> bool:
    return bool(math.isfinite(b[1]) and b[1] <= number <= b[2])


# ------------------------------------------------------------------ the section
def section(studies: Mapping[str, xr.Dataset]) -> list[str]:
    """6.0: the ensembles, the resolution by bands, the fit and the one table (issue 20)."""
    ens, under = studies.get(ENSEMBLE), studies.get(ENSEMBLE_UNDER)
    out = ["### 6.0 The level as an ensemble, and the reading chosen by fit (issue 20)\n"]
    if ens is None or not ens.sizes.get("case"):
        return out + ["No ensembles were run (the config has no `ensemble` block). The reading the "
                      "studies below rerun under is then the single-run rule's (6.4).\n"]
    span = F.claim_span(ens)
    cases = F.holding_cases(ens)
    settings = {c: [_setting_text(ens, lab) for lab in F.case_labels(ens, c)] for c in cases}
    a = ens.attrs
    length = float(ens.window.values[-1]) + float(a["window_length"])
    out.append(
        f"Each case as an ensemble of {a.get('ensemble_members', ens.sizes['member'])} members (member 0 "
        f"unperturbed; the others with each roller's revolution speed x "
        f"(1 + {a.get('ensemble_perturb', '?')} xi), seed {a.get('ensemble_seed', '?')}), {fmt(length, 3)} s "
        f"from the equilibrium start, at {' and '.join(settings[cases[0]])}; windowed PTP and RMS "
        f"({float(a['window_length']):g} s windows). A member's level: its median window over "
        f"{span[0]:g}-{span[1]:g} s; a case's: the median and 10-90 % band of its members' levels "
        "(the rules: `bearstudy.fit`, docs/reproduction.md, fixed before the runs).\n")
    out += _resolution(ens)
    inputs = F.fit_inputs(ens, under, span)
    try:
        chosen, why, rows = F.choose_by_fit(inputs)
    except ValueError as err:
        return out + [f"No reading chosen by fit: {err}.\n"]
    out += _table(ens, under, inputs, rows, chosen, span)
    out.append(f"**The reading chosen by fit: `{chosen}`** ({inputs[chosen]['readings']}): {why}.\n")
    out += _reproduced(inputs[chosen]["levels"], gravity_levels(under, chosen, span, ens), chosen)
    out += _closing(ens, under, inputs, span)
    out.append("6.1-6.4 below are round 2's single runs per setting (the ablation, its resolution check "
               "and the studies under the case its count rule selects); where a level differs, the "
               "ensembles above hold, and the reading chosen by fit replaces that selection.\n")
    return out


def _resolution(ens: xr.Dataset) -> list[str]:
    rows = F.resolution_by_bands(ens, spans(ens), metrics=("ptp", "rms"))
    if not rows:
        return ["Resolution by bands: every case ran at one setting only; no verdict.\n"]
    df = pd.DataFrame(rows)
    shown = []
    for (case, signal, metric), g in df.groupby(["case", "signal", "metric"], sort=False):
        cell = {}
        for r in g.to_dict("records"):
            n, ok = r["windows"], r["windows agreeing"]
            verdict = ("resolved" if r["resolved"] else "not resolved") if n else "no window"
            first = r["first disagreeing [s]"]
            extra = f", first off at {fmt(first, 3)} s" if math.isfinite(first) else ""
            lev = "" if r["levels agree"] else "; levels differ"
            cell[r["span"]] = f"{verdict} ({ok}/{n}{extra}{lev})" if n else verdict
        shown.append({"case": case, "signal": signal, "metric": metric.upper(), **cell})
    return ["**Resolution by bands** (two settings agree on a window when their 10-90 % bands "
            "overlap and their medians differ by at most the bands' mean width; resolved on a "
            "span: every window and the span's level agree; cells: windows agreeing / windows):\n",
            _md(pd.DataFrame(shown)) + "\n"]


def _table(ens: xr.Dataset, under: xr.Dataset | None, inputs: Mapping[str, Any], rows: list[dict],
           chosen: str, span: Sequence[float]) -> list[str]:
    """The one table: each holding case's level (median [10-90 %]) beside the paper's numbers."""
    cases = list(inputs)
    table = []
    for t in F.TARGETS:
        row = {"paper's number": f"{t.where}: {t.metric.upper()} {t.signal}"
               + (f" at {t.field} = {t.value:g} kg" if t.field else ""), "paper": fmt(t.paper, 4)}
        for c in cases:
            b = inputs[c]["levels"].get(t.key, (math.nan,) * 3)
            mark = " (holds)" if holds(b, t.paper) else ""
            row[f"`{c}`"] = band_text(b) + mark
        table.append(row)
    for field, (name, values, decrease) in MASS.items():
        row = {"paper's number": f"{name}: PTP x mass at 5 / 10 / 15 kg [N]",
               "paper": " / ".join(fmt(m * v[0], 3) for m, v in values.items())}
        for c in cases:
            key = name.lower().replace(" ", "")
            ms = [inputs[c]["levels"].get(f"{key} ptp {m:g}", (math.nan,) * 3)[0] * m for m in values]
            row[f"`{c}`"] = " / ".join(fmt(x, 3) for x in ms)
        table.append(row)
        row = {"paper's number": f"{name}: PTP change 5 -> 15 kg [%]", "paper": f"-{fmt(decrease, 3)}"}
        for c in cases:
            b = mass_decrease(inputs[c]["levels"], field)
            row[f"`{c}`"] = band_text(b) + (" (holds)" if holds(b, -decrease) else "")
        table.append(row)
    row = {"paper's number": "Sect 4.1: largest PTP deterioration over 0.2-5 g [%] (not scored)",
           "paper": fmt(paper.GRAVITY_DETERIORATION["ptp"], 3)}
    for c in cases:
        b = gravity_deterioration(gravity_levels(under, c, span, ens))
        row[f"`{c}`"] = band_text(b) + (" (holds)" if holds(b, paper.GRAVITY_DETERIORATION["ptp"]) else "")
    table.append(row)
    by = {r["case"]: r for r in rows}
    table.append({"paper's number": "score: mean |ln(ours / paper)| [band]", "paper": "0",
                  **{f"`{c}`": f"{fmt(by[c]['score'], 3)} [{fmt(by[c]['score lo'], 3)}-"
                               f"{fmt(by[c]['score hi'], 3)}]" + (" chosen" if c == chosen else
                                                                  " tied" if by[c]["tied with best"] else "")
                     for c in cases}})
    table.append({"paper's number": "printed readings", "paper": "all",
                  **{f"`{c}`": f"{inputs[c]['readings']} ({by[c]['n readings']})" for c in cases}})
    return [f"**The holding cases beside the paper** (level over {span[0]:g}-{span[1]:g} s: median "
            "[10-90 %] over members; Sect 3: both settings' members pooled; Tables 2-3: "
            "the `ensemble.under` members at each mass; \"holds\": the band holds the paper's number; "
            f"scored on {len(rows[0]['numbers'])} numbers):\n", _md(pd.DataFrame(table)) + "\n"]


def _reproduced(levels: Mapping[str, Sequence[float]], grav: Mapping[float, Sequence[float]],
                chosen: str) -> list[str]:
    yes, no = [], []
    for t in F.TARGETS:
        b = levels.get(t.key)
        if b is None or not math.isfinite(b[0]):
            continue
        text = f"{t.where} {t.metric.upper()} {t.signal}" + (f" at {t.value:g} kg" if t.field else "")
        (yes if holds(b, t.paper) else no).append(
            f"{text} ({fmt(t.paper, 4)}; ours {band_text(b)}" + ("" if holds(b, t.paper) else
                                                                  f", x{fmt(b[0] / t.paper, 3)}") + ")")
    for field, (name, _, decrease) in MASS.items():
        b = mass_decrease(levels, field)
        if math.isfinite(b[0]):
            (yes if holds(b, -decrease) else no).append(f"{name}'s PTP decrease (-{fmt(decrease, 3)} %; "
                                                         f"ours {band_text(b)} %)")
    g = gravity_deterioration(grav)
    if math.isfinite(g[0]):
        p = paper.GRAVITY_DETERIORATION["ptp"]
        (yes if holds(g, p) else no).append(f"Sect 4.1's largest PTP deterioration ({fmt(p, 3)} %; ours "
                                           f"{band_text(g)} %)")
    return [f"Under `{chosen}`, within the band: " + ("; ".join(yes) or "none") + ".\n",
            "Not within the band: " + ("; ".join(no) or "none") + ".\n"]


def _closing(ens: xr.Dataset, under: xr.Dataset | None, inputs: Mapping[str, Any],
             span: Sequence[float]) -> list[str]:
    """The closing note: per holding case and setting the PTP bands of ax_o and ay_o, and PTP x mass."""
    lines = [f"**Closing note** (issue 20): PTP over {span[0]:g}-{span[1]:g} s, median [10-90 %] over "
             "members, per holding case and setting; PTP x mass under it (Table 2: ax_o x m_out, "
             "Table 3: ax_i x m_in, medians):\n"]
    for c in inputs:
        parts = []
        for lab in F.case_labels(ens, c):
            x = F.pooled_level(ens, [lab], "ptp", "ax_o", span)
            y = F.pooled_level(ens, [lab], "ptp", "ay_o", span)
            parts.append(f"{_setting_text(ens, lab)}: ax_o {band_text(x)}, ay_o {band_text(y)} m s-2")
        pm = []
        for name, values, _ in MASS.values():
            key = name.lower().replace(" ", "")
            ms = [inputs[c]["levels"].get(f"{key} ptp {m:g}", (math.nan,) * 3)[0] * m for m in values]
            if any(math.isfinite(v) for v in ms):
                pm.append(f"{name} " + " / ".join(fmt(v, 3) for v in ms) + " N")
        lines.append(f"- `{c}`: " + "; ".join(parts) + ("; PTP x mass " + ", ".join(pm) if pm else "")
                     + ".\n")
    return lines
