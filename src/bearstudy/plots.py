"""The paper's figures from the study datasets.  Each function returns a matplotlib Figure;
axis labels come from the variables' ``long_name`` and ``units`` attributes.

No backend is chosen here: in a notebook the figures show inline, in a script ``plt.show()``
opens a window; the workflow's script chooses Agg.  Which study each figure is drawn from, and
where it goes in the report: :mod:`bearstudy.registry`.
"""

from __future__ import annotations

import os
import re
import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import xarray as xr
from matplotlib.lines import Line2D
from scipy import signal as sps

from . import metrics as M
from . import paper
from .io import atomic_path, figure_metadata, is_figure
from .studies import variants_of

NBSP = "\u00a0"  # textwrap splits at ASCII whitespace only
SQUASH = 4.0  # a point that alone would take more than 1 - 1/SQUASH of a panel's height is clipped
VARIANT_STYLE = {"consistent": {"ls": "-", "marker": "o"}, "paper": {"ls": "--", "marker": "s", "alpha": 0.8}}


def label(da: xr.DataArray, width: int = 42) -> str:
    """'long name [units]' from a variable's attributes, wrapped to fit beside an axis; what is
    in brackets or parentheses stays on one line ("[m s-2]", "(Fig 10)" are never split)."""
    name = str(da.attrs.get("long_name", da.name))
    units = da.attrs.get("units", "")
    text = f"{name} [{units}]" if units else name
    text = re.sub(r"[(\[][^)\]]*[)\]]", lambda m: m.group().replace(" ", NBSP), text)
    return textwrap.fill(text, width, break_long_words=False, break_on_hyphens=False).replace(NBSP, " ")


def _window(da: xr.DataArray, window: float) -> xr.DataArray:
    """The first ``window`` seconds of a sampled signal: round(window / step) samples."""
    step = float(da.time[1] - da.time[0])
    return da.isel(time=slice(0, max(2, round(window / step))))


def diverged_note(ds: xr.Dataset, variant: str) -> str | None:
    """'paper: 2 of 15 runs diverged (not plotted)', or None when none did."""
    sel = ds.diverged.sel(variant=variant)
    n = int(sel.sum())
    return f"{variant}: {n} of {sel.size} runs diverged (not plotted)" if n else None


def _note_handle(note: str) -> Line2D:
    """A legend entry that is only text (the divergence note: in the legend, not on a curve)."""
    return Line2D([], [], ls="none", marker="none", label=note)


def _red_notes(legend, notes: list[str]) -> None:
    for text in legend.get_texts():
        if text.get_text() in notes:
            text.set_color("tab:red")


def squashing_outliers(values: np.ndarray, squash: float = SQUASH) -> np.ndarray:
    """Mask of the points that squash the others: a largest (smallest) value is one when the
    rest span less than 1/``squash`` of the range with it; peeled one at a time, at most a
    tenth of the points and never below three left.  NaN is never an outlier."""
    v = np.asarray(values, dtype=float).ravel()
    out = np.zeros(v.size, bool)
    finite = np.flatnonzero(np.isfinite(v))
    for _ in range(max(1, finite.size // 10)):
        keep = finite[~out[finite]]
        if keep.size <= 3:
            break
        order = keep[np.argsort(v[keep])]
        lo, hi = v[order[0]], v[order[-1]]
        span_hi = v[order[-2]] - lo  # the rest without the largest
        span_lo = hi - v[order[1]]  # the rest without the smallest
        if hi - lo > squash * span_hi and span_hi <= span_lo:
            out[order[-1]] = True
        elif hi - lo > squash * span_lo:
            out[order[0]] = True
        else:
            break
    return out.reshape(np.shape(values))


def clip_outliers(ax, x: np.ndarray, y: np.ndarray, color, outliers: np.ndarray, ylim) -> None:
    """Mark points beyond ``ylim`` at the panel's edge with a triangle and their value."""
    x = np.asarray(x, dtype=float)
    middle = 0.5 * (np.nanmin(x) + np.nanmax(x))
    for xi, yi in zip(x[outliers], np.asarray(y)[outliers], strict=True):
        top = yi > ylim[1]
        edge = ylim[1] if top else ylim[0]
        left = xi > middle  # the text goes inwards
        ax.plot([xi], [edge], marker="^" if top else "v", ms=8, color=color, mec="0.2", clip_on=False,
                zorder=5)
        ax.annotate(f"{yi:.3g} (off scale)", (xi, edge), xytext=(-6 if left else 6, -12 if top else 6),
                    textcoords="offset points", ha="right" if left else "left", fontsize=7, color="0.15")


def read_measured(path: str | os.PathLike) -> pd.DataFrame:
    """A measured signal for Fig 4: CSV with columns time [s], ax, ay [m s-2]."""
    df = pd.read_csv(path)
    missing = {"time", "ax", "ay"} - set(df.columns)
    if missing:
        raise ValueError(f"{path}: the measured signal needs the columns time, ax, ay; "
                         f"missing {', '.join(sorted(missing))}")
    return df


def measured_ptp(measured: pd.DataFrame) -> tuple[float, float]:
    """PTP of the measured x and y accelerations."""
    return float(M.ptp(measured.ax.values)), float(M.ptp(measured.ay.values))


def ensemble_ptp_rows(ensemble: xr.Dataset, ensemble_under: xr.Dataset | None = None
                      ) -> dict[str, tuple[list[float], list[float], list[float]]]:
    """Fig 4's ensemble bars (issue 20): per holding case, label -> (medians, p10s, p90s) of the
    PTP level of ax_o and ay_o over the claim span, both settings' members pooled (bearstudy.fit);
    the reading chosen by fit first, marked, then the others; each labelled with its readings."""
    from . import fit as F

    span = F.claim_span(ensemble)
    inputs = F.fit_inputs(ensemble, ensemble_under, span)
    try:
        chosen = F.choose_by_fit(inputs)[0]
    except ValueError:
        chosen = None
    order = sorted(inputs, key=lambda c: c != chosen)
    rows = {}
    for c in order:
        lv = [inputs[c]["levels"][k] for k in ("sect3 ptp x", "sect3 ptp y")]
        tag = ", chosen by fit" if c == chosen else ""
        name = f"ensemble {c} ({inputs[c]['readings']}{tag}), {span[0]:g}-{span[1]:g} s"
        rows[name] = ([v[0] for v in lv], [v[1] for v in lv], [v[2] for v in lv])
    return rows


def fig4(ds: xr.Dataset, window: float = 0.1, measured: pd.DataFrame | None = None,
         ensemble: xr.Dataset | None = None, ensemble_under: xr.Dataset | None = None) -> plt.Figure:
    """Sect 3, Figs 4-5: x and y acceleration of the pedestal at the validation point, their
    spectra with the shaft, cage and roller-pass frequencies, and PTP against the paper's; with
    ``ensemble`` (results/ensemble.zarr), each holding case's ensemble median and 10-90 % band
    (``ensemble_ptp_rows``)."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), layout="constrained")
    main = "consistent" if "consistent" in variants_of(ds) else variants_of(ds)[0]
    run = ds.sel(variant=main)
    freqs = {k[len("frequency_"):]: float(v) for k, v in ds.attrs.items() if k.startswith("frequency_")}
    for row, (var, axis) in enumerate((("ax_o", "x"), ("ay_o", "y"))):
        ax = axes[row, 0]
        da = _window(run[var], window)
        ax.plot(da.time, da, lw=0.7, label=f"bearstudy ({main} model)")
        if measured is not None:
            m = measured[measured.time <= float(measured.time.iloc[0]) + window]
            ax.plot(m.time - m.time.iloc[0] + float(da.time[0]), m[f"a{axis}"], lw=0.6, color="0.4",
                    alpha=0.8, label="measured (config 'measured')")
        ax.set_xlabel(label(da.time))
        ax.set_ylabel(label(da))
        ax.set_title(f"{axis} direction, {window:g} s of the sampled window")
        ax.legend(fontsize=7, loc="upper right")
        # spectrum of the whole sampled window
        full = run[var].values
        if np.all(np.isfinite(full)):
            fs = 1.0 / float(run.time[1] - run.time[0])
            f, p = sps.periodogram(full - full.mean(), fs=fs, window="hann", scaling="spectrum")
            axes[0, 1].loglog(f[1:], np.sqrt(2 * p[1:]), lw=0.6, label=f"{axis} ({main})")
    spec = axes[0, 1]
    has_spectrum = bool(spec.lines)
    colors = ("k", "tab:green", "tab:red", "tab:purple")
    for (name, f0), color in zip(freqs.items(), colors, strict=False):
        spec.axvline(f0, color=color, ls=":", lw=1, label=f"{name} {f0:.1f} Hz")
    spec.set_xlim(5.0, None)
    spec.set_xlabel("frequency [Hz]")
    spec.set_ylabel(f"amplitude spectrum [{run['ax_o'].attrs.get('units', '')}]")
    spec.set_title("spectrum, with shaft, cage and roller-pass frequencies")
    spec.legend(fontsize=7)
    if not has_spectrum:
        spec.text(0.5, 0.5, "no spectrum: the run diverged", transform=spec.transAxes, ha="center")
    # PTP beside the paper's simulated and measured values (Sect 3)
    ax = axes[1, 1]
    rows = {f"ours, {v}": [float(ds.ptp.sel(variant=v, signal=s)) for s in ("ax_o", "ay_o")]
            for v in variants_of(ds)}
    rows["paper, simulated"] = [paper.VALIDATION_PTP["simulated"][a] for a in "xy"]
    rows["paper, measured"] = [paper.VALIDATION_PTP["measured"][a] for a in "xy"]
    if measured is not None:
        rows["measured (config)"] = measured_ptp(measured)
    bands = ensemble_ptp_rows(ensemble, ensemble_under) if ensemble is not None else {}
    x = np.arange(2)
    width = 0.8 / (len(rows) + len(bands))
    for k, (name, vals) in enumerate(rows.items()):
        bars = ax.bar(x + k * width, vals, width, label=name)
        ax.bar_label(bars, fmt="%.3g", fontsize=6)
    for k, (name, (med, lo, hi)) in enumerate(bands.items(), start=len(rows)):
        med, lo, hi = (np.asarray(v, float) for v in (med, lo, hi))
        bars = ax.bar(x + k * width, med, width, label=name, hatch="//" if k == len(rows) else None,
                      yerr=np.vstack([med - lo, hi - med]), capsize=2, ecolor="0.2")
        ax.bar_label(bars, fmt="%.3g", fontsize=6)
    ax.set_yscale("log")
    ax.set_xticks(x + 0.4 - width / 2, ["x (ax_o)", "y (ay_o)"])
    ax.set_ylabel(label(ds.ptp))
    ax.set_title("PTP against the paper's Sect 3 (ensembles: median, 10-90 %)" if bands else
                 "PTP: ours against the paper's Sect 3 values")
    ax.legend(fontsize=6 if bands else 7)
    fig.suptitle("Fig 4: pedestal acceleration at 3000 r/min, 20 N, 1 g")
    return fig


def fig6(ds: xr.Dataset) -> plt.Figure:
    """Sect 4.1, Fig 6: PTP, RMS, RM and K of the pedestal acceleration against gravity."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.4), layout="constrained")
    for ax, metric in zip(axes.flat, ("ptp", "rms", "rm", "kurtosis"), strict=True):
        for variant in variants_of(ds):
            for sig, color in (("ax_o", "tab:blue"), ("ay_o", "tab:orange")):
                da = ds[metric].sel(variant=variant, signal=sig)
                ax.plot(ds.gravity, da, color=color, label=f"{sig}, {variant} model",
                        **VARIANT_STYLE[variant])
        ax.set_xlabel(label(ds.gravity))
        ax.set_ylabel(label(ds[metric]))
        ax.set_yscale("log" if metric != "kurtosis" else "linear")
        ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
    handles, _ = axes[0, 0].get_legend_handles_labels()
    notes = [n for v in variants_of(ds) if (n := diverged_note(ds, v))]
    legend = fig.legend(handles + [_note_handle(n) for n in notes], [h.get_label() for h in handles] + notes,
                        loc="outside lower center", ncols=min(4, len(handles) + len(notes)), fontsize=8)
    _red_notes(legend, notes)
    fig.suptitle("Fig 6: vibration acceleration against gravity (3000 r/min, 20 N; dotted: 1 g)")
    return fig


def grid_figure(ds: xr.Dataset, var: str, title: str, signal: str | None = None,
                units: tuple[float, str] | None = None) -> plt.Figure:
    """Figs 7-10: one metric over the load x speed grid, against speed (a line per load) and
    against load (a line per speed), a row per model variant.  ``units`` = (factor, name)
    converts the variable (Fig 10: m -> um).  A point that would squash the rest of its row
    (:func:`squashing_outliers`) is drawn at the panel's edge with its value."""
    variants = variants_of(ds)
    fig, axes = plt.subplots(len(variants), 2, figsize=(12, 3.8 * len(variants)),
                             layout="constrained", squeeze=False)
    da_all = ds[var] if signal is None else ds[var].sel(signal=signal)
    if units is not None:
        da_all = (da_all * units[0]).assign_attrs(da_all.attrs, units=units[1])
    for row, variant in enumerate(variants):
        da = da_all.sel(variant=variant).transpose("load", "speed")
        outliers = squashing_outliers(da.values)
        kept = np.where(outliers, np.nan, da.values)
        ylim = None
        if outliers.any():
            lo, hi = np.nanmin(kept), np.nanmax(kept)
            pad = 0.08 * (hi - lo) if hi > lo else 0.1 * abs(hi) or 1.0
            ylim = (lo - pad, hi + pad)
        note = diverged_note(ds, variant)
        for col, (along, across) in enumerate((("speed", "load"), ("load", "speed"))):
            ax = axes[row, col]
            cmap = plt.get_cmap("viridis", max(2, ds.sizes[across]))
            for k, v in enumerate(ds[across].values):
                line = da.sel({across: v})
                (drawn,) = ax.plot(ds[along], line, color=cmap(k), **VARIANT_STYLE[variant],
                                   label=f"{across} = {v:g} {ds[across].attrs.get('units', '')}")
                if ylim is not None:
                    mask = outliers[k, :] if across == "load" else outliers[:, k]
                    clip_outliers(ax, ds[along].values, line.values, drawn.get_color(), mask, ylim)
            if ylim is not None:
                ax.set_ylim(*ylim)
            ax.ticklabel_format(axis="y", useOffset=False)
            ax.set_xlabel(label(ds[along]))
            ax.set_ylabel(label(da_all))
            ax.set_title(f"{variant} model")
            handles, labels = ax.get_legend_handles_labels()
            if note:
                handles, labels = handles + [_note_handle(note)], labels + [note]
            legend = ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
            _red_notes(legend, [note] if note else [])
    fig.suptitle(title + (f" ({signal})" if signal else ""))
    return fig


def fig7(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "roller_slip_rate", "Fig 7: roller slip rate (Eq 30) against load and speed")


def fig8(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "cage_slip_rate", "Fig 8: cage slip rate (Eq 32) against load and speed")


def fig9(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "ptp", "Fig 9: acceleration response against load and speed", signal="ax_o")


def fig10(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "roller_displacement", "Fig 10: roller displacement against load and speed",
                       units=(1e6, "\u00b5m"))


def mass_figure(ds: xr.Dataset, dim: str, var: str, title: str, window: float) -> plt.Figure:
    """Figs 11-12: a ring's x acceleration for each mass, the default model, on one y scale (the
    effect of the mass is the figure's point); each title quotes the PTP of the window drawn."""
    main = "consistent" if "consistent" in variants_of(ds) else variants_of(ds)[0]
    n = ds.sizes[dim]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.2 * n + 0.8), sharex=True, sharey=True,
                             layout="constrained", squeeze=False)
    units = ds[var].attrs.get("units", "")
    for ax, value in zip(axes[:, 0], ds[dim].values, strict=True):
        sel = {dim: value, "variant": main}
        full = ds[var].sel(sel)
        da = _window(full, window)
        step = float(full.time[1] - full.time[0])
        drawn, whole = da.sizes["time"] * step, full.sizes["time"] * step
        whole_ptp = float(ds.ptp.sel(sel).sel(signal=var))
        ax.plot(da.time, da, lw=0.7)
        ax.set_ylabel(label(da, width=28), fontsize=8)
        ax.set_title(f"{dim} = {value:g} {ds[dim].attrs.get('units', '')}: PTP {float(M.ptp(da.values)):.3g} "
                     f"{units} over the {drawn * 1e3:.3g} ms drawn ({whole_ptp:.3g} "
                     f"over the whole {whole * 1e3:.3g} ms sampled, as in the table)", fontsize=9)
    axes[-1, 0].set_xlabel(label(ds.time))
    fig.suptitle(f"{title} ({main} model)")
    return fig


def fig11(ds: xr.Dataset, window: float = 0.1) -> plt.Figure:
    return mass_figure(ds, "m_out", "ax_o", "Fig 11: outer raceway x acceleration against m_out", window)


def fig12(ds: xr.Dataset, window: float = 0.1) -> plt.Figure:
    return mass_figure(ds, "m_in", "ax_i", "Fig 12: inner raceway x acceleration against m_in", window)


def save(fig: plt.Figure, path: str | os.PathLike, dpi: int = 120) -> None:
    """Write a PNG atomically (temporary name, then rename) and close the figure."""
    with atomic_path(path, ours=is_figure) as tmp:  # never a user's file: only a figure of ours
        fig.savefig(tmp, dpi=dpi, format="png", metadata=figure_metadata())
    plt.close(fig)
