"""The figures' rules on small synthetic datasets (labels, outliers, divergence notes, shared
scales, units, the backend), and the registry's code fingerprint that decides which figures the
workflow re-renders."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import xarray as xr

from bearstudy import plots, registry

matplotlib.use("Agg")  # this test process draws to memory only


def grid_dataset(outlier: float | None = None, diverged: tuple[int, int] | None = None) -> xr.Dataset:
    """A load x speed study with a smooth metric; ``outlier`` multiplies one paper-variant
    point, ``diverged`` marks one paper-variant run diverged (NaN)."""
    load, speed = np.array([10.0, 20.0, 40.0]), np.array([1000.0, 2000.0, 3000.0, 4000.0])
    base = 1e-6 * (1 + load[:, None] / 10) * (1 + speed[None, :] / 4000)
    values = np.stack([base, 0.01 * base])
    div = np.zeros(values.shape, np.int8)
    if outlier is not None:
        values[1, 2, 3] *= outlier
    if diverged is not None:
        values[(1, *diverged)] = np.nan
        div[(1, *diverged)] = 1
    ptp = np.repeat(values[..., None], 2, axis=-1) * 1e6
    return xr.Dataset(
        {"roller_displacement": (("variant", "load", "speed"), values,
                                 {"units": "m", "long_name": "largest roller radial displacement (Fig 10)"}),
         "ptp": (("variant", "load", "speed", "signal"), ptp,
                 {"units": "m s-2", "long_name": "peak-to-peak acceleration"}),
         "diverged": (("variant", "load", "speed"), div, {"long_name": "run diverged"})},
        coords={"variant": ["consistent", "paper"], "signal": ["ax_o", "ay_o"],
                "load": ("load", load, {"units": "N", "long_name": "vertical load amplitude F_a"}),
                "speed": ("speed", speed, {"units": "r/min", "long_name": "shaft speed n"})})


def gravity_dataset() -> xr.Dataset:
    g = np.array([0.2, 1.0, 5.0])
    shape = (2, 3, 2)
    ds = xr.Dataset(
        {m: (("variant", "gravity", "signal"), np.full(shape, 1.0 + k), {"units": "m s-2", "long_name": m})
         for k, m in enumerate(("ptp", "rms", "rm", "kurtosis"))},
        coords={"variant": ["consistent", "paper"], "signal": ["ax_o", "ay_o"],
                "gravity": ("gravity", g, {"units": "g0", "long_name": "gravitational acceleration"})})
    div = np.zeros((2, 3), np.int8)
    div[1, 2] = 1
    for m in ("ptp", "rms", "rm", "kurtosis"):
        ds[m].values[1, 2] = np.nan
    return ds.assign(diverged=(("variant", "gravity"), div))


def mass_dataset(window_samples: int = 100) -> xr.Dataset:
    """Two masses, 300 samples; the signal grows after the first third, so that the PTP of the
    drawn window differs from the whole run's."""
    t = 0.01 + np.arange(300) / 20000
    grow = np.where(np.arange(300) < window_samples, 1.0, 3.0)
    ax = np.stack([grow * np.sin(2 * np.pi * 1000 * t), 0.2 * grow * np.sin(2 * np.pi * 1000 * t)])[None]
    ptp = np.ptp(ax, axis=-1)[..., None]
    return xr.Dataset(
        {"ax_o": (("variant", "m_out", "time"), ax,
                  {"units": "m s-2", "long_name": "outer ring acceleration x"}),
         "ptp": (("variant", "m_out", "signal"), ptp, {"units": "m s-2", "long_name": "PTP"})},
        coords={"variant": ["consistent"], "signal": ["ax_o"],
                "m_out": ("m_out", [5.0, 15.0], {"units": "kg"}),
                "time": ("time", t, {"units": "s", "long_name": "time"})})


@pytest.mark.parametrize("width", [12, 20, 30, 42])
def test_label_never_splits_units_or_parentheses(width):
    da = xr.DataArray([1.0], attrs={"long_name": "largest roller radial displacement (Fig 10)",
                                    "units": "m s-2"})
    text = plots.label(da, width)
    lines = text.splitlines()
    assert "[m s-2]" in lines[-1] and any("(Fig 10)" in line for line in lines)
    assert text.replace("\n", " ") == "largest roller radial displacement (Fig 10) [m s-2]"


def test_importing_plots_keeps_the_callers_backend():
    code = ("import matplotlib; matplotlib.use('svg'); import bearstudy.plots; "
            "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_squashing_outliers():
    trend = np.array([1.0, 2, 4, 8, 16, 32])  # a steep trend is no outlier
    assert not plots.squashing_outliers(trend).any()
    spiked = np.array([[1.0, 2, 3], [4, 5, 900], [np.nan, 6, 7]])
    assert plots.squashing_outliers(spiked).tolist() == [[False] * 3, [False, False, True], [False] * 3]
    low = np.array([10.0, 11, 12, 13, -500, 12])
    assert plots.squashing_outliers(low).tolist() == [False] * 4 + [True, False]
    assert not plots.squashing_outliers(np.array([1.0, 100.0])).any()  # too few points to judge


def test_fig10_in_micrometres_with_the_outlier_marked_off_scale():
    ds = grid_dataset(outlier=300.0)
    fig = plots.fig10(ds)
    consistent, paper = fig.axes[0], fig.axes[2]
    assert "[µm]" in consistent.get_ylabel()
    assert 9 < consistent.get_ylim()[1] < 12  # 10 um at the largest load and speed
    assert not consistent.yaxis.get_major_formatter().get_useOffset()
    top = paper.get_ylim()[1]
    assert top < 0.1 and float(ds.roller_displacement.sel(variant="paper").max()) * 1e6 > 1.0
    texts = [t.get_text() for t in paper.texts]
    assert any("off scale" in t for t in texts), texts
    plots.plt.close(fig)


def test_divergence_note_is_in_the_legend_not_on_the_axes():
    fig = plots.fig9(grid_dataset(diverged=(0, 1)))
    paper = fig.axes[2]
    assert not paper.texts
    assert "paper: 1 of 12 runs diverged (not plotted)" in [t.get_text() for t in paper.get_legend().texts]
    plots.plt.close(fig)
    fig = plots.fig6(gravity_dataset())
    assert not any(ax.texts for ax in fig.axes)
    assert "paper: 1 of 3 runs diverged (not plotted)" in [t.get_text() for t in fig.legends[0].texts]
    plots.plt.close(fig)


def test_mass_figure_shares_its_y_scale_and_quotes_the_ptp_drawn():
    ds = mass_dataset()
    fig = plots.mass_figure(ds, "m_out", "ax_o", "Fig 11", window=100 / 20000)
    a, b = fig.axes
    assert a.get_shared_y_axes().joined(a, b) and a.get_ylim() == b.get_ylim()
    for ax in (a, b):
        drawn = ax.lines[0].get_ydata()
        assert len(drawn) == 100
        ptp_drawn = f"PTP {np.ptp(drawn):.3g} m s-2 over the 5 ms drawn"
        assert ptp_drawn in ax.get_title(), ax.get_title()
    assert f"({float(ds.ptp[0, 0, 0]):.3g} over the whole 15 ms" in a.get_title()
    plots.plt.close(fig)


def test_every_registered_figure_and_table_resolves_and_has_its_own_caption():
    """The caption templates (Jinja, as snakemake --report renders them) give each entry its block."""
    from types import SimpleNamespace

    from jinja2 import Environment

    env = Environment(trim_blocks=True, lstrip_blocks=True)  # snakemake.report's settings
    report = Path(__file__).parents[1] / "workflow" / "report"
    for kind, file, products in (("fig", "figures.rst", registry.FIGURES),
                                 ("table", "tables.rst", registry.TABLES)):
        template = env.from_string((report / file).read_text())
        for name, spec in products.items():
            assert callable(spec.resolve()), name
            job = SimpleNamespace(wildcards=SimpleNamespace(**{kind: name}))
            text = template.render(snakemake=job).strip()
            assert text and "bearstudy.registry" not in text, (name, text)  # not the fallback
            assert registry.category(name).endswith(spec.section)
    cats = sorted({registry.category(n) for n in [*registry.FIGURES, *registry.TABLES]})
    assert [c.split(". ", 1)[1] for c in cats] == list(registry.SECTIONS)  # sorted by name = paper order
    sect42 = sorted((registry.labels(n) for n in registry.FIGURES if registry.FIGURES[n].section.startswith(
        "Sect 4.2")), key=lambda lab: lab["#"])
    assert [lab["item"] for lab in sect42] == ["Fig 7", "Fig 8", "Fig 9", "Fig 10"]


@pytest.fixture
def source(tmp_path, monkeypatch):
    """A copy of the package's source that code_hash reads."""
    root = tmp_path / "bearstudy"
    shutil.copytree(registry.SOURCE, root, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(registry, "SOURCE", root)
    return root


def hashes() -> dict[str, str]:
    return {name: registry.code_hash(name) for name in [*registry.FIGURES, *registry.TABLES]}


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, old
    path.write_text(text.replace(old, new))


def changed(before: dict[str, str]) -> set[str]:
    registry._module_tree.cache_clear()  # the copy was edited
    return {name for name, h in hashes().items() if h != before[name]}


@pytest.mark.parametrize("module, old, new, expect", [
    ("plots", '"""Sect 4.1, Fig 6: PTP', '"""Sect 4.1, Fig 6 (edited): PTP', {"fig6"}),
    ("plots", '    variants = variants_of(ds)\n    fig, axes = plt.subplots(len(variants), 2,',
     '    variants = variants_of(ds)  # edited\n    fig, axes = plt.subplots(len(variants), 2,',
     {"fig7", "fig8", "fig9", "fig10"}),
    ("plots", 'SQUASH = 4.0', 'SQUASH = 5.0', {"fig7", "fig8", "fig9", "fig10"}),
    ("metrics", "    return np.ptp(x, axis=axis)", "    return np.max(x, axis) - np.min(x, axis)",
     {"fig4", "fig11", "fig12"}),
    ("plots", "No backend is chosen here", "No backend is ever chosen here", set()),
    ("comparisons", '"""Table 1: every parameter as used', '"""Table 1 (edited): every parameter as used',
     {"table1"}),
])
def test_code_hash_changes_for_exactly_the_figures_whose_code_changed(source, module, old, new, expect):
    registry._module_tree.cache_clear()
    before = hashes()
    edit(source / f"{module}.py", old, new)
    assert changed(before) == expect
