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
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax = fig.add_subplot()
    seen: set[str] = set()
    fmin = np.inf
    for k, (name, ds) in enumerate(sets.items()):
        speed = np.broadcast_to(ds["speed"].values[:, None], ds["frequency"].shape)
        f = ds["frequency"].values
        labels = ds["label"].values
        for label in sorted({str(v) for v in labels.ravel()} - {"", "rigid/phase"}):
            sel = (labels == label) & (f > 0)
            if not sel.any():
                continue
            tag = f"{label} {name}".strip()
            ax.scatter(speed[sel], f[sel], s=14, marker=MARKERS[k % len(MARKERS)],
                       color=LABEL_COLOURS.get(label, "0.5"), alpha=0.8,
                       label=tag if tag not in seen else None)
            seen.add(tag)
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
    ax.set_title(title or f"Campbell diagram: frozen-time modes ({'load peak' if at == 'peak' else at}), "
                          f"{ds0.attrs.get('variant', '')} model")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig
