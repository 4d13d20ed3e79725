"""The paper's figures from the study datasets.  Each function returns a matplotlib Figure;
axis labels come from the variables' ``long_name`` and ``units`` attributes."""

from __future__ import annotations

import os
from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import xarray as xr  # noqa: E402
from scipy import signal as sps  # noqa: E402

from . import metrics as M  # noqa: E402
from . import paper  # noqa: E402
from .io import atomic_path  # noqa: E402
from .studies import variants_of  # noqa: E402

VARIANT_STYLE = {"consistent": {"ls": "-", "marker": "o"}, "paper": {"ls": "--", "marker": "s", "alpha": 0.8}}


def label(da: xr.DataArray, width: int = 42) -> str:
    """'long name [units]' from a variable's attributes, wrapped to fit beside an axis."""
    import textwrap

    name = da.attrs.get("long_name", da.name)
    units = da.attrs.get("units", "")
    return textwrap.fill(f"{name} [{units}]" if units else str(name), width)


def _window(da: xr.DataArray, window: float) -> xr.DataArray:
    t0 = float(da.time[0])
    return da.sel(time=slice(t0, t0 + window))


def _note_diverged(ax, ds: xr.Dataset, variant: str) -> None:
    sel = ds.diverged.sel(variant=variant)
    n = int(sel.sum())
    if n:
        ax.text(0.02, 0.02, f"{variant}: {n} of {sel.size} runs diverged (not plotted)",
                transform=ax.transAxes, fontsize=7, color="tab:red")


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


def fig4(ds: xr.Dataset, window: float = 0.1, measured: pd.DataFrame | None = None) -> plt.Figure:
    """Sect 3, Figs 4-5: x and y acceleration of the pedestal at the validation point, their
    spectra with the shaft, cage and roller-pass frequencies, and PTP against the paper's."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), constrained_layout=True)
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
    x = np.arange(2)
    width = 0.8 / len(rows)
    for k, (name, vals) in enumerate(rows.items()):
        bars = ax.bar(x + k * width, vals, width, label=name)
        ax.bar_label(bars, fmt="%.3g", fontsize=6)
    ax.set_yscale("log")
    ax.set_xticks(x + 0.4 - width / 2, ["x (ax_o)", "y (ay_o)"])
    ax.set_ylabel(label(ds.ptp))
    ax.set_title("PTP: ours against the paper's Sect 3 values")
    ax.legend(fontsize=7)
    fig.suptitle("Fig 4: pedestal acceleration at 3000 r/min, 20 N, 1 g")
    return fig


def fig6(ds: xr.Dataset) -> plt.Figure:
    """Sect 4.1, Fig 6: PTP, RMS, RM and K of the pedestal acceleration against gravity."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    for ax, metric in zip(axes.flat, ("ptp", "rms", "rm", "kurtosis"), strict=True):
        for variant in variants_of(ds):
            for sig, color in (("ax_o", "tab:blue"), ("ay_o", "tab:orange")):
                da = ds[metric].sel(variant=variant, signal=sig)
                ax.plot(ds.gravity, da, color=color, label=f"{sig}, {variant}", **VARIANT_STYLE[variant])
            _note_diverged(ax, ds, variant)
        ax.set_xlabel(label(ds.gravity))
        ax.set_ylabel(label(ds[metric]))
        ax.set_yscale("log" if metric != "kurtosis" else "linear")
        ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
        ax.legend(fontsize=7)
    fig.suptitle("Fig 6: vibration acceleration against gravity (3000 r/min, 20 N)")
    return fig


def grid_figure(ds: xr.Dataset, var: str, title: str, signal: str | None = None) -> plt.Figure:
    """Figs 7-10: one metric over the load x speed grid, against speed (a line per load) and
    against load (a line per speed), a row per model variant."""
    variants = variants_of(ds)
    fig, axes = plt.subplots(len(variants), 2, figsize=(11, 3.6 * len(variants)),
                             constrained_layout=True, squeeze=False)
    da_all = ds[var] if signal is None else ds[var].sel(signal=signal)
    for row, variant in enumerate(variants):
        da = da_all.sel(variant=variant)
        for col, (along, across) in enumerate((("speed", "load"), ("load", "speed"))):
            ax = axes[row, col]
            cmap = plt.get_cmap("viridis", max(2, ds.sizes[across]))
            for k, v in enumerate(ds[across].values):
                ax.plot(ds[along], da.sel({across: v}), color=cmap(k), **VARIANT_STYLE[variant],
                        label=f"{across} = {v:g} {ds[across].attrs.get('units', '')}")
            ax.set_xlabel(label(ds[along]))
            ax.set_ylabel(label(da_all))
            ax.set_title(f"{variant} model")
            ax.legend(fontsize=7)
            _note_diverged(ax, ds, variant)
    fig.suptitle(title + (f" ({signal})" if signal else ""))
    return fig


def fig7(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "roller_slip_rate", "Fig 7: roller slip rate (Eq 30) against load and speed")


def fig8(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "cage_slip_rate", "Fig 8: cage slip rate (Eq 32) against load and speed")


def fig9(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "ptp", "Fig 9: acceleration response against load and speed", signal="ax_o")


def fig10(ds: xr.Dataset) -> plt.Figure:
    return grid_figure(ds, "roller_displacement", "Fig 10: roller displacement against load and speed")


def mass_figure(ds: xr.Dataset, dim: str, var: str, title: str, window: float) -> plt.Figure:
    """Figs 11-12: a ring's x acceleration for each mass, the default model."""
    main = "consistent" if "consistent" in variants_of(ds) else variants_of(ds)[0]
    n = ds.sizes[dim]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.2 * n + 0.8), sharex=True, constrained_layout=True,
                             squeeze=False)
    for ax, value in zip(axes[:, 0], ds[dim].values, strict=True):
        da = _window(ds[var].sel({dim: value, "variant": main}), window)
        ptp = float(ds.ptp.sel({dim: value, "variant": main, "signal": var}))
        ax.plot(da.time, da, lw=0.7)
        ax.set_ylabel(label(da), fontsize=8)
        ax.set_title(f"{dim} = {value:g} {ds[dim].attrs.get('units', '')}: PTP {ptp:.3g} "
                     f"{da.attrs.get('units', '')}", fontsize=9)
    axes[-1, 0].set_xlabel(label(ds.time))
    fig.suptitle(f"{title} ({main} model)")
    return fig


def fig11(ds: xr.Dataset, window: float = 0.1) -> plt.Figure:
    return mass_figure(ds, "m_out", "ax_o", "Fig 11: outer raceway x acceleration against m_out", window)


def fig12(ds: xr.Dataset, window: float = 0.1) -> plt.Figure:
    return mass_figure(ds, "m_in", "ax_i", "Fig 12: inner raceway x acceleration against m_in", window)


FIGURES: Mapping[str, object] = {"fig4": fig4, "fig6": fig6, "fig7": fig7, "fig8": fig8, "fig9": fig9,
                                 "fig10": fig10, "fig11": fig11, "fig12": fig12}


def save(fig: plt.Figure, path: str | os.PathLike, dpi: int = 120) -> None:
    """Write a PNG atomically (temporary name, then rename) and close the figure."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
