"""Issue 20: the level of the Eq 5 regime as an ensemble statistic, its resolution judged by
bands, and the printed reading chosen by how well it fits the paper's numbers.

Three fixed rules, stated in docs/reproduction.md ("Issue 20: the reading chosen by fit") before
any production run, tested on constructed inputs (tests/test_fit.py); no threshold here is tuned
to a paper number:

* **A member's level** over a span [start, end): the median of its windowed values (PTP or RMS,
  ``ablation.windowed``) over the windows that start in the span (``member_levels``).  **A case's
  level**: the median and the 10-90 % band of the members' levels (``band``).
* **Resolution by bands** (``bands_agree``): two settings agree on a window (or a span's level)
  when their 10-90 % bands overlap AND their medians differ by at most the mean of the two
  bands' widths.  A case is *resolved* on a span when the two settings agree on every window of
  it and on the span's level (``resolution_by_bands``).
* **The reading chosen by fit** (``score``, ``choose_by_fit``): each holding case is scored by
  the mean over the paper's numbers it can be held to (``TARGETS``: Sect 3's PTP in x and y,
  Tables 2-3's PTP and RMS at 5, 10 and 15 kg) of |ln(our median / paper)|; the score's band is
  [mean of each number's smallest, mean of its largest |ln(x / paper)| for x in that number's
  10-90 % band] (0 for a number whose band holds the paper's).  The lowest score wins; a case
  whose score band overlaps the winner's ties with it, and among the tied the fewest changed
  readings wins (then the lower score).  Only numbers that every scored case has enter (a number
  some case has no result for is dropped for all, and listed).  PTP x mass is PTP times the
  paper's own mass, so |ln| of it equals the PTP's and it is not counted twice; Sect 4.1's 24.1 %
  is a ratio between grid points, not a level, and is reported beside the score, not in it.

Light on purpose: numpy, pandas and xarray only (no Numba, no integrators).
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import paper

#: The span the claims about the regime's level use [s] (issue 20: "over 1.2-2.5 s").
CLAIM_SPAN = (1.2, 2.5)
#: The spans the resolution verdict is also given over: round 2's check past the onset, the
#: first settled windows, and the claim span.
SPANS = {"0.9-1.4 s": (0.9, 1.4), "1.0-1.8 s": (1.0, 1.8), "1.9-2.5 s": (1.9, 2.5),
         "1.0-2.5 s": (1.0, 2.5), "1.2-2.5 s": CLAIM_SPAN}
#: The band's percentiles over members.
P_LO, P_HI = 10.0, 90.0


@dataclass(frozen=True)
class Target:
    """One number the paper states that a case's level can be held to."""

    key: str       # 'sect3 ptp x', 'table2 ptp 5', ...
    where: str     # the paper's place
    field: str     # '' (the validation point) or the grid field (m_out, m_in)
    value: float   # the grid value (nan for the validation point)
    signal: str    # ax_o, ay_o, ax_i
    metric: str    # ptp, rms
    paper: float   # the paper's number [m s-2]


def _targets() -> tuple[Target, ...]:
    sim = paper.VALIDATION_PTP["simulated"]
    out = [Target("sect3 ptp x", "Sect 3 (simulated)", "", math.nan, "ax_o", "ptp", sim["x"]),
           Target("sect3 ptp y", "Sect 3 (simulated)", "", math.nan, "ay_o", "ptp", sim["y"])]
    for table, field, signal, values in (("Table 2", "m_out", "ax_o", paper.TABLE2),
                                         ("Table 3", "m_in", "ax_i", paper.TABLE3)):
        for mass, (ptp, rms) in values.items():
            for metric, number in (("ptp", ptp), ("rms", rms)):
                out.append(Target(f"{table.lower().replace(' ', '')} {metric} {mass:g}", table, field,
                                  float(mass), signal, metric, float(number)))
    return tuple(out)


#: Every number the fit scores against (Sect 3: 2; Table 2: 6; Table 3: 6).
TARGETS = _targets()


# ------------------------------------------------------------------ levels and bands
def member_levels(values: np.ndarray, windows: np.ndarray, span: Sequence[float]) -> np.ndarray:
    """(member, window) -> (member,): each member's median over the windows starting in
    [span[0], span[1]) (NaN where a member has no finite window there)."""
    values = np.asarray(values, float)
    windows = np.asarray(windows, float)
    sel = (windows >= span[0] - 1e-12) & (windows < span[1] - 1e-12)
    if not sel.any():
        return np.full(values.shape[0], np.nan)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(values[:, sel], axis=1)


def band(values: Any) -> tuple[float, float, float]:
    """(median, p10, p90) of the finite values over members (NaN if none)."""
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    if not v.size:
        return (math.nan, math.nan, math.nan)
    return (float(np.median(v)), float(np.percentile(v, P_LO)), float(np.percentile(v, P_HI)))


def bands_agree(a: Sequence[float], b: Sequence[float]) -> dict[str, Any]:
    """Two (median, p10, p90) bands: do they overlap, do their medians differ by at most the mean
    of the two widths, and both (``agree``).  NaN anywhere: no agreement."""
    ma, la, ha = (float(x) for x in a)
    mb, lb, hb = (float(x) for x in b)
    if not all(math.isfinite(x) for x in (ma, la, ha, mb, lb, hb)):
        return {"overlap": False, "medians agree": False, "agree": False, "median gap": math.nan,
                "mean width": math.nan}
    overlap = la <= hb + 1e-12 and lb <= ha + 1e-12
    width = 0.5 * ((ha - la) + (hb - lb))
    gap = abs(ma - mb)
    close = gap <= width + 1e-12 * max(abs(ma), abs(mb), 1.0)
    return {"overlap": overlap, "medians agree": close, "agree": overlap and close,
            "median gap": gap, "mean width": width}


def window_bands(values: np.ndarray) -> np.ndarray:
    """(member, window) -> (window, 3): per window the (median, p10, p90) over members."""
    values = np.asarray(values, float)
    return np.array([band(values[:, w]) for w in range(values.shape[1])]).reshape(-1, 3)


def compare_settings(a: np.ndarray, b: np.ndarray, windows: np.ndarray,
                     spans: Mapping[str, Sequence[float]] = SPANS) -> list[dict[str, Any]]:
    """Resolution by bands of one case and signal: ``a``, ``b`` (member, window) at two settings
    (members may differ in number) on the common ``windows``.  One row per span: the windows in
    it, how many agree (``bands_agree``), the first that does not, both settings' level bands
    (``member_levels`` + ``band``), whether the levels agree, and ``resolved`` (every window and
    the level agree; False for a span with no window)."""
    windows = np.asarray(windows, float)
    wa, wb = window_bands(a), window_bands(b)
    ok = np.array([bands_agree(wa[i], wb[i])["agree"] for i in range(windows.size)], bool)
    rows = []
    for name, span in spans.items():
        sel = (windows >= span[0] - 1e-12) & (windows < span[1] - 1e-12)
        la, lb = band(member_levels(a, windows, span)), band(member_levels(b, windows, span))
        lev = bands_agree(la, lb)
        bad = windows[sel & ~ok]
        rows.append({"span": name, "windows": int(sel.sum()), "windows agreeing": int((sel & ok).sum()),
                     "first disagreeing [s]": float(bad[0]) if bad.size else math.nan,
                     "level a": la, "level b": lb, "levels agree": lev["agree"],
                     "resolved": bool(sel.any() and ok[sel].all() and lev["agree"])})
    return rows


# ------------------------------------------------------------------ the fit
def distance_band(level: Sequence[float], number: float) -> tuple[float, float, float]:
    """|ln(x / number)| at the median, and its smallest and largest for x in [p10, p90] (the
    smallest is 0 when the band holds the number).  NaN for a non-positive or missing level."""
    m, lo, hi = (float(x) for x in level)
    if not all(math.isfinite(x) and x > 0 for x in (m, lo, hi)):
        return (math.nan, math.nan, math.nan)
    d = [abs(math.log(x / number)) for x in (m, lo, hi)]
    smallest = 0.0 if lo <= number <= hi else min(d[1], d[2])
    return (d[0], smallest, max(d[1], d[2]))


def score(levels: Mapping[str, Sequence[float]], targets: Sequence[Target] = TARGETS,
          keys: Sequence[str] | None = None) -> dict[str, Any]:
    """A case's fit: ``levels`` maps a target key to its (median, p10, p90); the mean over
    ``keys`` (default: every target the case has a finite level for) of |ln(median / paper)|,
    the score's band (mean smallest, mean largest), and the numbers used."""
    by_key = {t.key: t for t in targets}
    if keys is None:
        keys = [t.key for t in targets if t.key in levels
                and math.isfinite(distance_band(levels[t.key], t.paper)[0])]
    d = np.array([distance_band(levels[k], by_key[k].paper) for k in keys], float).reshape(-1, 3)
    if not d.size or not np.isfinite(d).all():
        return {"score": math.nan, "score lo": math.nan, "score hi": math.nan, "numbers": list(keys)}
    return {"score": float(d[:, 0].mean()), "score lo": float(d[:, 1].mean()),
            "score hi": float(d[:, 2].mean()), "numbers": list(keys)}


def n_readings(readings: str) -> int:
    """The number of printed readings a case has on ('beta+roller_inertia' -> 2; 'none' -> 0)."""
    return 0 if readings in ("", "none") else len(readings.split("+"))


def choose_by_fit(cases: Mapping[str, Mapping[str, Any]],
                  targets: Sequence[Target] = TARGETS) -> tuple[str, str, list[dict[str, Any]]]:
    """The reading chosen by fit (module doc).  ``cases``: name -> {"readings": 'beta+...',
    "levels": {target key: (median, p10, p90)}}.  Returns the chosen case, why (one sentence),
    and one row per case (score, band, readings, numbers used, tied with the best).  Raises
    ValueError without a case, or when no number is common to every case."""
    if not cases:
        raise ValueError("choose_by_fit needs at least one case")
    have = {name: {t.key for t in targets if t.key in c["levels"]
                   and math.isfinite(distance_band(c["levels"][t.key], t.paper)[0])}
            for name, c in cases.items()}
    common = [t.key for t in targets if all(t.key in h for h in have.values())]
    if not common:
        raise ValueError("no number of the paper is common to every case: nothing to score")
    dropped = [t.key for t in targets if t.key not in common and any(t.key in h for h in have.values())]
    rows = []
    for name, c in cases.items():
        s = score(c["levels"], targets, common)
        text = str(c["readings"])
        rows.append({"case": name, "readings": text, "n readings": n_readings(text), **s,
                     "dropped": dropped})
    best = min(rows, key=lambda r: r["score"])
    tied = [r for r in rows if r["score lo"] <= best["score hi"] + 1e-12
            and best["score lo"] <= r["score hi"] + 1e-12]
    chosen = min(tied, key=lambda r: (r["n readings"], r["score"]))
    for r in rows:
        r["tied with best"] = r in tied
        r["chosen"] = r["case"] == chosen["case"]
    factor = math.exp(chosen["score"])
    why = (f"the lowest mean |ln(ours / paper)| over {len(common)} of the paper's numbers "
           f"({chosen['score']:.3g}, a typical factor of x{factor:.3g})" if chosen is best else
           f"its score band ({chosen['score lo']:.3g}-{chosen['score hi']:.3g}) overlaps that of the "
           f"best-scoring `{best['case']}` ({best['score']:.3g}) and it has fewer printed readings "
           f"({chosen['n readings']} against {best['n readings']})")
    if len(tied) > 1 and chosen is best:
        others = ", ".join(f"`{r['case']}`" for r in tied if r is not best)
        why += f"; tied within the bands with {others}, and it has the fewest printed readings of those"
    if dropped:
        why += f"; left out (not every case has a result): {', '.join(dropped)}"
    return chosen["case"], why, rows


# ------------------------------------------------------------------ from the ensemble stores
def claim_span(ds: Any) -> tuple[float, float]:
    """The span of a store's levels (its ``claim_span`` attribute, the config's
    ``ensemble.claim``; else CLAIM_SPAN)."""
    import json

    raw = ds.attrs.get("claim_span")
    return tuple(float(v) for v in json.loads(raw)) if raw else CLAIM_SPAN  # type: ignore[return-value]


def _base_of(ds: Any) -> list[str]:
    """Each case's holding case (the ``base`` coordinate; else the name before '__')."""
    if "base" in ds.coords:
        return [str(v) for v in ds["base"].values]
    return [str(c).split("__")[0] for c in ds["case"].values]


def holding_cases(ens: Any) -> list[str]:
    """The ensemble's holding cases, in the config's order."""
    return list(dict.fromkeys(_base_of(ens)))


def case_labels(ens: Any, base: str) -> list[str]:
    """The ensemble's cases (one per setting) of one holding case."""
    return [str(c) for c, b in zip(ens["case"].values, _base_of(ens), strict=True) if b == base]


def pooled_level(ds: Any, labels: Sequence[str], metric: str, signal: str,
                 span: Sequence[float]) -> tuple[float, float, float]:
    """The band of the member levels over ``span`` of every member of the cases ``labels``
    pooled (the members of both resolving settings: the level's band covers both)."""
    windows = ds["window"].values
    parts = [member_levels(ds[metric].sel(case=c, signal=signal).transpose("member", "window").values,
                           windows, span) for c in labels]
    return band(np.concatenate(parts) if parts else np.array([]))


def sect3_levels(ens: Any, base: str, span: Sequence[float] = CLAIM_SPAN) -> dict[str, tuple]:
    """Sect 3's targets of one holding case from results/ensemble.zarr (both settings pooled)."""
    labels = case_labels(ens, base)
    return {t.key: pooled_level(ens, labels, t.metric, t.signal, span) for t in TARGETS if not t.field}


def under_levels(under: Any, base: str, span: Sequence[float] = CLAIM_SPAN) -> dict[str, tuple]:
    """Tables 2-3's targets of one holding case from results/ensemble_under.zarr."""
    out: dict[str, tuple] = {}
    if under is None:
        return out
    bases = _base_of(under)
    for t in TARGETS:
        if not t.field:
            continue
        labels = [str(c) for c, b in zip(under["case"].values, bases, strict=True)
                  if b == base and str(under["field"].sel(case=c).values) == t.field
                  and math.isclose(float(under["value"].sel(case=c)), t.value)]
        if labels:
            out[t.key] = pooled_level(under, labels, t.metric, t.signal, span)
    return out


def fit_inputs(ens: Any, under: Any = None, span: Sequence[float] = CLAIM_SPAN) -> dict[str, dict[str, Any]]:
    """choose_by_fit's input: per holding case its printed readings and every target's level."""
    out = {}
    for base in holding_cases(ens):
        first = case_labels(ens, base)[0]
        readings = str(ens["readings"].sel(case=first).values) if "readings" in ens.coords else ""
        out[base] = {"readings": readings, "levels": {**sect3_levels(ens, base, span),
                                                       **under_levels(under, base, span)}}
    return out


def resolution_by_bands(ens: Any, spans: Mapping[str, Sequence[float]] = SPANS,
                        metrics: Sequence[str] = ("ptp", "rms")) -> list[dict[str, Any]]:
    """Per holding case with two or more settings, signal and metric: each further setting
    against the first by ``compare_settings``, one row per span."""
    rows = []
    windows = ens["window"].values
    for base in holding_cases(ens):
        labels = case_labels(ens, base)
        for other in labels[1:]:
            for signal in map(str, ens["signal"].values):
                for metric in metrics:
                    a = ens[metric].sel(case=labels[0], signal=signal).transpose("member", "window").values
                    b = ens[metric].sel(case=other, signal=signal).transpose("member", "window").values
                    for row in compare_settings(a, b, windows, spans):
                        rows.append({"case": base, "setting a": _setting(ens, labels[0]),
                                     "setting b": _setting(ens, other), "signal": signal,
                                     "metric": metric, **row})
    return rows


def _setting(ds: Any, label: str) -> str:
    if "setting_name" in ds.coords:
        return str(ds["setting_name"].sel(case=label).values)
    return label.split("__", 1)[-1]
