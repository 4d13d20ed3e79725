"""The workflow's jobs, one function each: ``workflow/scripts/*.py`` unpack ``snakemake`` and
call these.  Every job logs to its log file and writes its outputs atomically.

The top floor of the package (docs/architecture.md): a job imports what it runs (the runner,
the aggregates, the plots, the report) when it runs, and no module of bearstudy imports this one."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import xarray as xr

from .io import atomic_path, open_result, write_result
from .plans import Case, Study
from .settings import SOLVER_FIELDS, SolverSettings
from .studies import study_dims

log = logging.getLogger("bearstudy")


@contextlib.contextmanager
def logged(path: str | os.PathLike | None, what: str) -> Iterator[None]:
    """Send logging, warnings and the progress bar (stderr) to the job's log file."""
    if path is None:
        yield
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh, contextlib.redirect_stderr(fh):
        handler = logging.StreamHandler(fh)
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        logging.captureWarnings(True)
        start = time.perf_counter()
        log.info("start: %s", what)
        try:
            yield
        except BaseException:
            log.exception("failed: %s", what)
            raise
        finally:
            log.info("done in %.2f s: %s", time.perf_counter() - start, what)
            log.removeHandler(handler)


def timed_write(ds: xr.Dataset, output: str) -> None:
    """``write_result``, its wall time in the job's log ('written ... in X s': the writing share
    of a job that benchmarks/pipeline.py reads)."""
    start = time.perf_counter()
    write_result(ds, output)
    log.info("written %s in %.3f s", output, time.perf_counter() - start)


def simulate_case(spec: Mapping[str, Any], output: str, log_path: str | None = None) -> None:
    """One operating point -> one zarr store."""
    from .runner import run_case  # Numba: imported only by the jobs that simulate

    case = Case.from_spec(spec)
    with logged(log_path, f"simulate {case.study}/{case.name}: {case.params} {case.solver}"):
        ds = run_case(case, progress=False)  # no progress frames in the log file
        log.info("status %s, wall %.2f s, %s accepted steps", ds.attrs["status"],
                 ds.attrs.get("wall_time", 0), ds.attrs.get("n_accepted"))
        if ds.attrs["status"] != "ok":
            log.warning("diverged: %s", ds.attrs["failure"])
        timed_write(ds, output)


def study_from_specs(name: str, specs: Sequence[Mapping[str, Any]]) -> Study:
    cases = [Case.from_spec(s) for s in specs]
    return Study(name, study_dims(name), {c.name: c for c in cases})


def aggregate_study(name: str, specs: Sequence[Mapping[str, Any]], inputs: Sequence[str], output: str,
                    log_path: str | None = None) -> None:
    """A study's runs -> one zarr store with the grid as dimensions."""
    from .aggregate import aggregate

    with logged(log_path, f"aggregate {name}: {len(specs)} cases"):
        study = study_from_specs(name, specs)
        paths = dict(zip(study.cases, inputs, strict=True))
        ds = aggregate(study, paths)
        log.info("dimensions %s", dict(ds.sizes))
        timed_write(ds, output)


def plot_figure(name: str, inputs: Sequence[str], output: str, log_path: str | None = None,
                stores: Mapping[str, str] | None = None, **options: Any) -> None:
    """A figure of ``registry.FIGURES`` -> PNG, from one store per study it names (and the
    optional stores of its ``extra``, keyword -> path, where the config plans them)."""
    from . import plots, registry  # matplotlib: imported only by the jobs that draw

    with logged(log_path, f"plot {name}"):
        datasets = [open_result(p) for p in inputs]
        kwargs = {**registry.FIGURES[name].kwargs, **options,
                  **{k: open_result(p) for k, p in (stores or {}).items()}}
        if "measured" in kwargs:
            kwargs["measured"] = plots.read_measured(kwargs["measured"]) if kwargs["measured"] else None
        fig = registry.FIGURES[name].resolve()(*datasets, **kwargs)
        plots.save(fig, output)


def make_table(name: str, inputs: Sequence[str], csv: str, md: str, log_path: str | None = None) -> None:
    """A table of ``registry.TABLES`` (Tables 1-3) -> CSV and Markdown."""
    from . import registry, report

    with logged(log_path, f"table {name}"):
        spec = registry.TABLES[name]
        df = spec.resolve()(*[open_result(p) for p in inputs], **spec.kwargs)
        report.write_table(df, csv, md, spec.title)


def write_report(inputs: Mapping[str, str], output: str, log_path: str | None = None,
                 measured: str | None = None) -> None:
    """results/report.md from every study store."""
    from . import plots, report

    with logged(log_path, "report"):
        studies: dict[str, xr.Dataset] = {name: open_result(p) for name, p in inputs.items()}
        measured_ptp = plots.measured_ptp(plots.read_measured(measured)) if measured else None
        text = report.build_report(studies, measured_ptp)
        with atomic_path(output) as tmp:
            tmp.write_text(text)


# ------------------------------------------------------------------ the ablation's jobs (issue 13)
def progress_logger(log: Callable[[str], None], duration: float,
                    every: float = 0.1) -> Callable[[float], None]:
    """A callback for ``simulate(report=...)``: one log line per ``every`` simulated seconds."""
    start = time.perf_counter()
    state = {"next": every}

    def report(t: float) -> None:
        if t + 1e-12 >= state["next"] or t >= duration:
            log(f"simulated {t:.3f} of {duration:.3f} s, wall {time.perf_counter() - start:.1f} s")
            while state["next"] <= t + 1e-12:
                state["next"] += every

    return report


def settings_summary(solver: Mapping[str, Any]) -> str:
    s = SolverSettings(**solver)
    d = asdict(s)
    keys = ("method", "rtol", "atol_scale", "max_step", "h", "duration")
    return ", ".join(f"{k} {d[k]:g}" if isinstance(d[k], float) else f"{k} {d[k]}" for k in keys)


def simulate_ablation_case(spec: Mapping[str, Any], output: str, log_path: str | None = None,
                           every: float = 0.1) -> None:
    """One ablation or resolution case -> one zarr store, a log line per ``every`` simulated s."""
    from .runner import run_case  # Numba: imported only by the jobs that simulate

    case = Case.from_spec(spec)
    with logged(log_path, f"simulate {case.study}/{case.name}: {case.description}; "
                          f"{settings_summary(case.solver)}"):
        ds = run_case(case, report=progress_logger(log.info, float(case.solver["duration"]), every))
        log.info("status %s, wall %.2f s, %s accepted steps", ds.attrs["status"],
                 ds.attrs.get("wall_time", 0), ds.attrs.get("n_accepted"))
        if ds.attrs["status"] != "ok":
            log.warning("diverged: %s", ds.attrs["failure"])
        timed_write(ds, output)


def aggregate_ablation(name: str, specs: Sequence[Mapping[str, Any]], inputs: Sequence[str], output: str,
                       window: float, log_path: str | None = None) -> None:
    """The ablation's (or the resolution check's) runs -> one zarr store of windowed metrics."""
    from .ablation import aggregate

    with logged(log_path, f"aggregate {name}: {len(specs)} cases, windows of {window:g} s"):
        cases = [Case.from_spec(s) for s in specs]
        study = Study(name, ("case",), {c.name: c for c in cases})
        ds = aggregate(study, dict(zip(study.cases, inputs, strict=True)), window)
        log.info("dimensions %s", dict(ds.sizes))
        timed_write(ds, output)


def plot_ablation(input_path: str, output: str, log_path: str | None = None,
                  resolution: str | None = None) -> None:
    """Windowed PTP against time, one line per case -> PNG."""
    from . import plots_ablation

    with logged(log_path, "plot the ablation's windowed PTP"):
        fig = plots_ablation.windowed_ptp(open_result(input_path),
                                          open_result(resolution) if resolution else None)
        plots_ablation.save(fig, output)


# ------------------------------------------------------------------ the ensembles' jobs (issue 23)
def simulate_ensemble_case(spec: Mapping[str, Any], output: str, log_path: str | None = None,
                 threads: int | None = None, every: float = 0.1) -> None:
    """One case's ensemble -> one zarr store (results/runs/ensemble/CASE.zarr); a log line per
    member and ``every`` simulated seconds, and the integration, build and write times."""
    from .ensemble import resolve_threads, simulate_ensemble
    from .params import Params

    case = Case.from_spec(spec["case"])
    members, perturb, seed = int(spec["members"]), float(spec["perturb"]), int(spec["seed"])
    if threads is not None:  # snakemake's threads, at most the CPUs the job may run on (a SLURM
        threads = min(int(threads), resolve_threads(None, members))  # allocation, taskset)
    with logged(log_path, f"ensemble {case.name}: {members} members, perturb {perturb:g}, seed {seed}; "
                          f"{case.description}; {settings_summary(case.solver)}"):
        duration = float(case.solver.get("duration", SOLVER_FIELDS["duration"].default))
        marks = {k: every for k in range(members)}

        def report(k: int, t: float) -> None:
            if t + 1e-12 >= marks[k] or t >= duration:
                log.info("member %d: simulated %.3f of %.3f s", k, t, duration)
                while marks[k] <= t + 1e-12:
                    marks[k] += every

        ds = simulate_ensemble(Params.from_dict(case.params), SolverSettings(**case.solver),
                               members=members, perturb=perturb, seed=seed, threads=threads,
                               tolerate_divergence=case.tolerate_divergence, report=report)
        ds.attrs.update(study=case.study, case=case.name, case_coords=json.dumps(case.coords),
                        case_description=case.description)
        log.info("status %s on %d threads: integration %.2f s, start state and datasets %.2f s, "
                 "%d accepted steps", ds.attrs["status"], ds.attrs["ensemble_threads"],
                 ds.attrs["wall_time_integrate"], ds.attrs["wall_time"] - ds.attrs["wall_time_integrate"],
                 int(ds.n_accepted.sum()))
        for k, why in json.loads(ds.attrs["failures"]).items():
            log.warning("member %s diverged: %s", k, why)
        timed_write(ds, output)


def aggregate_ensemble(specs: Sequence[Mapping[str, Any]], inputs: Sequence[str], output: str, window: float,
                       log_path: str | None = None, study_name: str | None = None,
                       signals: Sequence[str] | None = None, claim: Sequence[float] | None = None) -> None:
    """The ensembles' stores -> results/ensemble.zarr, or results/ensemble_under.zarr with
    ``study_name`` 'ensemble_under' and the inner ring's signals (``aggregate_ensembles``)."""
    from .ensemble import ENSEMBLE, aggregate_ensembles

    name = study_name or ENSEMBLE
    with logged(log_path, f"aggregate the ensembles ({name}): {len(specs)} cases, windows of {window:g} s"):
        cases = [Case.from_spec(s["case"]) for s in specs]
        study = Study(name, ("case",), {c.name: c for c in cases})
        ds = aggregate_ensembles(study, dict(zip(study.cases, inputs, strict=True)), window, signals, claim)
        log.info("dimensions %s", dict(ds.sizes))
        timed_write(ds, output)


def aggregate_ensemble_under(specs: Sequence[Mapping[str, Any]], inputs: Sequence[str], output: str,
                             window: float, log_path: str | None = None,
                             claim: Sequence[float] | None = None) -> None:
    """The ensembles under the holding cases (Tables 2-3, gravity) -> results/ensemble_under.zarr,
    with the inner ring's signals (``ablation.UNDER_SIGNALS``)."""
    from .ablation import UNDER_SIGNALS
    from .ensemble import ENSEMBLE_UNDER

    aggregate_ensemble(specs, inputs, output, window, log_path, study_name=ENSEMBLE_UNDER,
                       signals=UNDER_SIGNALS, claim=claim)
