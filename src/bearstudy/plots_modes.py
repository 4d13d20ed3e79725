"""Campbell-style figure of the linearised model's modes (``modes.campbell``).

No backend is chosen at import: the caller's (or matplotlib's default) is kept.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

#: Colour of each mode label (labels not listed are grey).
LABEL_COLOURS = {
    "pocket": "tab:blue", "pocket (collective)": "tab:red", "radial contact": "tab:green",
    "inner ring": "tab:purple", "outer ring/pedestal": "tab:brown", "rings in phase": "tab:olive",
    "rings in antiphase": "tab:pink", "spin": "tab:cyan", "cage rotation": "tab:orange",
}
LINES = (("f_shaft", "1x shaft", "-"), ("f_cage", "cage (FTF)", "--"),
         ("f_bpfo", "BPFO", "-."), ("f_bpfi", "BPFI", ":"))
MARKERS = ("o", "s", "^", "D", "v", "P")


def campbell_figure(data: xr.Dataset | Mapping[str, xr.Dataset], title: str | None = None):
    """Mode frequencies against shaft speed, coloured by label (oscillatory modes only, log
    scale), with the 1x shaft, cage (FTF) and roller-pass (BPFO, BPFI) lines.  ``data`` is one
    ``campbell`` Dataset or a mapping {name: Dataset} (e.g. one per load), drawn with one marker
    each.  Returns the Figure."""
    from matplotlib.figure import Figure

    sets = {"": data} if isinstance(data, xr.Dataset) else dict(data)
    if not sets:
        raise ValueError("campbell_figure needs at least one Dataset")
    from matplotlib.lines import Line2D

    fig = Figure(figsize=(9, 5.5), layout="constrained")
    ax = fig.add_subplot()
    used: dict[str, None] = {}
    fmin = np.inf
    for k, ds in enumerate(sets.values()):
        speed = np.broadcast_to(ds["speed"].values[:, None], ds["frequency"].shape)
        f = ds["frequency"].values
        labels = ds["label"].values
        for label in sorted({str(v) for v in labels.ravel()} - {"", "rigid/phase"}):
            sel = (labels == label) & (f > 0)
            if not sel.any():
                continue
            ax.scatter(speed[sel], f[sel], s=14, marker=MARKERS[k % len(MARKERS)],
                       color=LABEL_COLOURS.get(label, "0.5"), alpha=0.7)
            used[label] = None
            fmin = min(fmin, float(f[sel].min()))
    ds0 = next(iter(sets.values()))
    for var, name, ls in LINES:
        ax.plot(ds0["speed"], ds0[var], color="k", ls=ls, lw=1, label=name)
        fmin = min(fmin, float(ds0[var].min()))
    ax.set_yscale("log")
    ax.set_ylim(bottom=max(fmin / 2, 1e-3))
    ax.set_xlabel(f"{ds0.speed.attrs.get('long_name', 'speed')} [{ds0.speed.attrs.get('units', '')}]")
    ax.set_ylabel(f"{ds0.frequency.attrs.get('long_name', 'frequency')} [Hz]")
    at = ds0.attrs.get("at", "")
    ax.set_title(title or f"Campbell diagram, {ds0.attrs.get('variant', '')} model\n"
                          f"frozen-time modes at the {'load peak' if at == 'peak' else 'equilibrium start'}",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    handles = [Line2D([], [], ls="", marker="o", color=LABEL_COLOURS.get(lab, "0.5"), label=lab)
               for lab in used]
    handles += ax.get_legend_handles_labels()[0]
    if len(sets) > 1 or next(iter(sets)):
        handles += [Line2D([], [], ls="", marker=MARKERS[k % len(MARKERS)], color="0.4", label=str(name))
                    for k, name in enumerate(sets)]
    ax.legend(handles=handles, fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig
