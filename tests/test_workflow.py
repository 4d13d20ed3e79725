"""The reproduction workflow end to end on the tiny config, its rerun semantics (dry runs),
its lint, its config validation, and the notebook against its results."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import ROOT, copy_workflow, snakemake

from bearstudy import open_result

STUDY_DIMS = {"validation": ("variant",), "gravity": ("variant", "gravity"),
              "load_speed": ("variant", "load", "speed"), "mass_out": ("variant", "m_out"),
              "mass_in": ("variant", "m_in"), "causes": ("cause",)}
FIGURES = ["fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12"]


def tiny_config() -> dict:
    return yaml.safe_load((ROOT / ".test" / "config.yaml").read_text())


def planned_jobs(proc) -> dict[str, int]:
    """rule -> count from the 'Job stats' table of a dry run."""
    text = proc.stdout + proc.stderr
    if "Nothing to be done" in text:
        return {}
    table = text.split("Job stats:")[1].split("\n\n")[0]
    jobs = {}
    for line in table.splitlines()[3:]:
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit() and parts[0] != "total":
            jobs[parts[0]] = int(parts[1])
    return jobs


def test_every_study_dataset_has_its_grid_units_and_finite_values(tiny_run):
    cfg = tiny_config()
    for study, dims in STUDY_DIMS.items():
        ds = open_result(tiny_run / "results" / f"{study}.zarr")
        assert tuple(d for d in ds.ptp.dims if d != "signal") == dims, study
        if study == "causes":
            assert list(ds.cause.values) == [c["name"] for c in cfg["causes"]]
            continue
        assert list(ds.variant.values) == cfg["variants"]
        for dim, values in cfg["studies"][study].get("grid", {}).items():
            np.testing.assert_array_equal(ds[dim].values, sorted(values))
            assert ds[dim].attrs["units"] and ds[dim].attrs["long_name"]
        for name, var in ds.data_vars.items():
            assert "long_name" in var.attrs, (study, name)
            if var.dtype.kind == "f" and name != "failure_time":
                assert "units" in var.attrs, (study, name)
        ok = ds.diverged == 0
        assert bool(ok.sel(variant="consistent").all()), f"{study}: a default-model run diverged"
        assert np.all(np.isfinite(ds.ptp.where(ok).values[np.broadcast_to(ok.values[..., None],
                                                                          ds.ptp.shape)]))
        assert np.all(np.isfinite(ds.ax_o.sel(variant="consistent").values))
        assert ds.attrs["param_k_i"] == 6.02e9 and "solver_rtol" in ds.attrs


def test_query_by_grid_value(tiny_run):
    ls = open_result(tiny_run / "results" / "load_speed.zarr")
    one = ls.cage_slip_rate.sel(variant="consistent", speed=3000, load=40)
    run = open_result(tiny_run / "results" / "runs" / "load_speed" / "consistent_load40_speed3000.zarr")
    assert float(one) == float(run.cage_slip_rate)


def test_recorded_divergence_is_a_result_not_a_crash(tiny_run):
    causes = open_result(tiny_run / "results" / "causes.zarr")
    budget = causes.sel(cause="budget")
    assert int(budget.diverged) == 1 and 0 < float(budget.failure_time) < 0.03
    assert np.isnan(float(budget.ptp.sel(signal="ax_o")))
    assert "step budget" in json.loads(causes.attrs["failures"])["budget"]
    report = (tiny_run / "results" / "report.md").read_text()
    assert "`causes/budget`" in report and "diverged at t =" in report


def test_figures_tables_and_report_exist_and_are_well_formed(tiny_run):
    res = tiny_run / "results"
    for fig in FIGURES:
        data = (res / "figures" / f"{fig}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, fig
    t1 = pd.read_csv(res / "tables" / "table1.csv")
    assert {"r_r", "k_i", "m_out", "speed"} <= set(t1["name"])
    assert float(t1.set_index("name").loc["k_i", "value used"]) == 6.02e9
    for table, dim in (("table2", "m_out [kg]"), ("table3", "m_in [kg]")):
        df = pd.read_csv(res / "tables" / f"{table}.csv")
        assert list(df[dim]) == ["5", "15", "decrease 5->15 [%]"]
        assert np.all(np.isfinite(df["PTP, ours consistent"])) and (df["PTP, ours consistent"] > 0).all()
        assert (res / "tables" / f"{table}.md").read_text().count("|") > 20
    report = (res / "report.md").read_text()
    for heading in ("## 1. Sect 3", "## 2. Sect 4.1", "## 3. Sect 4.2", "## 4. Sect 4.3",
                    "## 5. Conclusions", "## 6. Magnitudes", "## 7. Runs that diverged"):
        assert heading in report
    for number in ("103.58", "79.95", "123.21", "72.42", "24.1", "133.6", "126.6", "66.9", "64.1"):
        assert number in report, number
    assert report.count("holds") >= 10
    assert "nan" not in re.sub(r"n/a", "", report.lower().replace("nanoseconds", ""))


def test_nothing_to_do_after_a_run(tiny_run):
    assert planned_jobs(snakemake(tiny_run, "-n")) == {}


def planned_figures(proc) -> set[str]:
    """The figures a dry run would draw."""
    return set(re.findall(r"output: results/figures/(\w+)\.png", proc.stdout + proc.stderr))


def test_rerun_semantics(tiny_run, tmp_path, monkeypatch):
    """Editing one figure's function in plots.py re-renders only that figure, editing a helper
    the figures of one study share re-renders those, editing the script re-renders all; adding a
    grid value simulates only the new case; a single figure target builds alone."""
    work = copy_workflow(tmp_path / "w")
    shutil.copytree(tiny_run / "results", work / "results")
    shutil.copytree(tiny_run / ".snakemake", work / ".snakemake",
                    ignore=shutil.ignore_patterns("locks", "log", "incomplete"))
    shutil.copytree(ROOT / "src", work / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    monkeypatch.setenv("PYTHONPATH", str(work / "src"))  # the workflow reads this copy's plots.py
    assert planned_jobs(snakemake(work, "-n")) == {}

    plots = work / "src" / "bearstudy" / "plots.py"
    original = plots.read_text()
    for old, new, figures in (
            ('"""Sect 4.1, Fig 6: PTP', '"""Sect 4.1, Fig 6 (edited): PTP', {"fig6"}),
            ("    variants = variants_of(ds)\n", "    variants = variants_of(ds)  # edited\n",
             {"fig7", "fig8", "fig9", "fig10"})):
        assert original.count(old) == 1, old
        plots.write_text(original.replace(old, new))
        proc = snakemake(work, "-n")
        assert planned_jobs(proc) == {"plot_figure": len(figures), "all": 1}
        assert planned_figures(proc) == figures
    plots.write_text(original)
    assert planned_jobs(snakemake(work, "-n")) == {}
    script = work / "workflow" / "scripts" / "plot_figure.py"
    stat = script.stat()
    script.write_text(script.read_text() + "# a comment: the code changed\n")
    assert set(FIGURES) <= planned_figures(snakemake(work, "-n"))  # every figure: scripts rerun by mtime
    script.write_text(script.read_text().replace("# a comment: the code changed\n", ""))
    os.utime(script, ns=(stat.st_atime_ns, stat.st_mtime_ns))

    cfg = tiny_config()
    cfg["studies"]["gravity"]["grid"]["gravity"].append(3.0)
    (work / "more.yaml").write_text(yaml.safe_dump(cfg))
    proc = snakemake(work, "-n", config="more.yaml")
    jobs = planned_jobs(proc)
    assert jobs["simulate_case"] == 2  # gravity 3 for both variants, nothing else
    assert jobs["aggregate_study"] == 1 and planned_figures(proc) == {"fig6"}
    assert {"plot_figure", "write_report"} <= set(jobs)

    fresh = copy_workflow(tmp_path / "fresh")
    proc = snakemake(fresh, "-n", "results/figures/fig6.png")
    n_gravity = len(cfg["variants"]) * (len(cfg["studies"]["gravity"]["grid"]["gravity"]) - 1)
    assert planned_jobs(proc) == {"simulate_case": n_gravity, "aggregate_study": 1, "plot_figure": 1}
    assert planned_figures(proc) == {"fig6"}


def test_measured_signal_is_overlaid_and_reported(tiny_run, tmp_path):
    work = copy_workflow(tmp_path / "w")
    shutil.copytree(tiny_run / "results", work / "results")
    shutil.copytree(tiny_run / ".snakemake", work / ".snakemake",
                    ignore=shutil.ignore_patterns("locks", "log", "incomplete"))
    t = np.arange(400) / 20000
    pd.DataFrame({"time": t, "ax": 50 * np.sin(2 * np.pi * 267 * t), "ay": 30 * np.cos(2 * np.pi * 50 * t)}
                 ).to_csv(work / "measured.csv", index=False)
    cfg = tiny_config()
    cfg["measured"] = "measured.csv"
    (work / "m.yaml").write_text(yaml.safe_dump(cfg))
    proc = snakemake(work, "-n", config="m.yaml")
    assert planned_jobs(proc) == {"plot_figure": 1, "write_report": 1, "all": 1}
    assert planned_figures(proc) == {"fig4"}
    before = (work / "results" / "figures" / "fig4.png").read_bytes()
    snakemake(work, "-j1", config="m.yaml")
    assert (work / "results" / "figures" / "fig4.png").read_bytes() != before
    assert "measured (config)" in (work / "results" / "report.md").read_text()


def test_default_model_fault_fails_its_job_and_leaves_no_output(tmp_path):
    work = copy_workflow(tmp_path / "w")
    cfg = tiny_config()
    cfg["studies"]["gravity"]["solver"] = {"max_steps": 2500}
    (work / "f.yaml").write_text(yaml.safe_dump(cfg))
    target = "results/runs/gravity/consistent_gravity1.zarr"
    proc = snakemake(work, "-j1", target, config="f.yaml", check=False)
    assert proc.returncode != 0
    assert not (work / target).exists() and not list((work / target).parent.glob(".*tmp*"))
    log = (work / "results" / "logs" / "simulate" / "gravity" / "consistent_gravity1.log").read_text()
    assert "SimulationError" in log and "step budget" in log and "t = " in log


def test_snakemake_html_report(tiny_run, tmp_path):
    """Figures and tables grouped by paper section (numbered categories, in order), none under
    'Other', one caption each.  Written outside the shared run, which other tests (test_slurm)
    compare file by file."""
    from bearstudy import registry

    proc = snakemake(tiny_run, "--report", str(tmp_path / "report.html"))
    html = (tmp_path / "report.html").read_text(errors="replace")
    assert proc.returncode == 0 and "fig6.png" in html
    categories = json.loads(re.search(r"categories = (\{.*?\});", html).group(1))
    assert "Other" not in categories
    where = {Path(f).stem: cat for cat, subs in categories.items() for files in subs.values() for f in files}
    for name in [*FIGURES, "table1", "table2", "table3"]:
        assert where[name] == registry.category(name), name
    numbered = sorted(c for c in categories if c[0].isdigit())
    assert numbered == [f"{k + 1}. {s}" for k, s in enumerate(registry.SECTIONS)]
    for caption in ("Fig 4 (Sect 3)", "Fig 6 (Sect 4.1)", "Fig 10 (Sect 4.2): largest roller",
                    "Fig 12 (Sect 4.3)",
                    "Table 1 (Sect 3): every parameter", "Table 2 (Sect 4.3): PTP and RMS of the outer",
                    "Table 3 (Sect 4.3): PTP and RMS of the inner"):
        assert caption in html, caption


def test_lint_is_clean():
    work = ROOT
    proc = snakemake(work, "--lint", check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Lints for" not in proc.stdout + proc.stderr


@pytest.mark.parametrize("edit, message", [
    (lambda c: c["studies"]["gravity"]["grid"].update(gravity=[0.2, -1.0]),
     r"studies\.gravity\.grid\.gravity\[1\]: gravity = -1\.0 is invalid: allowed is a finite number >= 0"),
    (lambda c: c["studies"]["load_speed"]["grid"].update(speed=[0, 1000]),
     r"studies\.load_speed\.speed = 0 is invalid: the studies need rotation"),
    (lambda c: c["solver"].update(settle=0.05),
     r"solver: settle = 0\.05 s is invalid: allowed is 0 <= settle < duration"),
    (lambda c: c["params"].update(m_ot=5),
     r"params\.m_ot is unknown; did you mean 'm_out'\?"),
    (lambda c: c["studies"]["mass_in"]["grid"].update(m_in=[5, 5]),
     r"non-unique elements|must be unique"),
    (lambda c: c.update(variants=["consistent", "printed"]),
     r"variants\[1\] = 'printed' is invalid: allowed is one of 'consistent', 'paper'"),
])
def test_bad_config_stops_before_any_job(tmp_path, edit, message):
    work = copy_workflow(tmp_path / "w")
    cfg = tiny_config()
    edit(cfg)
    (work / "bad.yaml").write_text(yaml.safe_dump(cfg))
    proc = snakemake(work, "-j1", config="bad.yaml", check=False)
    assert proc.returncode != 0
    assert re.search(message, proc.stdout + proc.stderr), proc.stdout + proc.stderr
    assert not (work / "results").exists()


def test_notebook_runs_against_the_results(tiny_run):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(ROOT / "notebooks" / "explore.ipynb", as_version=4)
    os.environ["BEARSTUDY_RESULTS"] = str(tiny_run / "results")
    try:
        NotebookClient(nb, timeout=300, kernel_name="python3",
                       resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    finally:
        del os.environ["BEARSTUDY_RESULTS"]
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("cage slip rate" in str(o) for o in outputs)
    # every plot cell (tag 'figure': xarray, a time series, a spectrum, bearstudy.plots) shows one
    # image inline: no backend switched off, no '<Figure size ...>' text in place of the image
    plot_cells = [c for c in nb.cells if "figure" in c.metadata.get("tags", [])]
    assert len(plot_cells) >= 4
    for cell in plot_cells:
        images = [o for o in cell.outputs if "image/png" in o.get("data", {})]
        assert len(images) == 1, cell.source
        assert not any("<Figure size" in str(o.get("data", {}).get("text/plain", "")) for o in cell.outputs
                       if "image/png" not in o.get("data", {})), cell.source
