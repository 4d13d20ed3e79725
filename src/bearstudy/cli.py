"""Command line of bearstudy: simulate one operating point, or show a stored run or study.

Bad input exits with status 2 and one line naming the field, the value and the allowed range
(a traceback only with --debug); a solver fault or a start state that cannot be found exits with
status 1 and writes nothing.  Every option of ``bearstudy simulate`` is generated from the field
tables (``params.FIELDS``, ``settings.SOLVER_FIELDS``): their unit, long name, default and choices.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from importlib.metadata import version
from typing import Any

from .options import parse_set as _parse_set  # --set (options.py: below the CLI; modes reads it too)
from .params import FIELDS, VARIANTS, Field, ParameterError, Params
from .settings import SOLVER_FIELDS

DESCRIPTION = ("The cylindrical roller bearing-pedestal model of Li et al.: simulate one operating "
               "point, show a stored run or study, or list the modes of the linearised model.")


def _help(spec: Field) -> str:
    """'long name [unit] (default X)'."""
    unit = f" [{spec.unit}]" if spec.unit and spec.unit != "1" else ""
    default = spec.default
    shown = f"{default:g}" if isinstance(default, float) else str(default).lower() if isinstance(
        default, bool) else str(default)
    return f"{spec.long_name}{unit} (default {shown})".replace("%", "%%")


def _metavar(spec: Field) -> str:
    if spec.choices is None:
        return "X"
    if set(spec.choices) == {False, True}:
        return "{true,false}"
    return "{" + ",".join(str(c) for c in spec.choices) + "}"


def _add_fields(group: argparse._ArgumentGroup, fields: Mapping[str, Field]) -> None:
    for name, spec in fields.items():
        group.add_argument(f"--{name.replace('_', '-')}", dest=name, default=None,
                           metavar=_metavar(spec), help=_help(spec))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bearstudy", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"%(prog)s {version('bearstudy')}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser(
        "simulate", help="simulate one operating point and store it as zarr", allow_abbrev=False,
        usage="%(prog)s --out STORE [--variant V] [--PARAMETER VALUE ...] [--SETTING VALUE ...]",
        description="Simulate one operating point; print the headline metrics. Defaults: Table 1 "
                    "of the paper and the Sect 3 validation case (3000 r/min, 20 N, 1 g).")
    sim.add_argument("--out", required=True, help="output zarr store")
    sim.add_argument("--no-progress", action="store_true", help="no progress bar")
    model = sim.add_argument_group("model parameters (bearstudy.FIELDS)")
    model.add_argument("--variant", choices=tuple(VARIANTS), default="consistent",
                       help="model variant: presets every switch below not given explicitly "
                            "(default consistent)")
    _add_fields(model, FIELDS)
    model.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="a model parameter by its name, e.g. --set mu_c=0.001 (repeatable)")
    _add_fields(sim.add_argument_group("solver settings (bearstudy.settings.SOLVER_FIELDS)"),
                SOLVER_FIELDS)
    from .ensemble import add_cli_options  # --ensemble N --perturb SIZE (issue 23)

    add_cli_options(sim)
    show = sub.add_parser("show", help="print a stored run or study: status, metrics, settings",
                          description="Print what a store holds: a run's status, metrics and "
                                      "settings, or a study's grid and metric table.")
    show.add_argument("store", help="a zarr store written by bearstudy")
    # bearstudy.modes loads Numba: its options are added only when the command is 'modes' (main)
    sub.add_parser("modes", help="modes of the linearised model at an operating point (frequencies, "
                   "growth rates, damping ratios; --csv)", add_help=False, prefix_chars="\0")
    from .diagnose_cli import add_parser as add_diagnose  # issue 22: parser and handler in their module

    add_diagnose(sub)
    return parser


def _modes_parser() -> argparse.ArgumentParser:
    """The parser of ``bearstudy modes`` with its options (bearstudy.modes.add_cli: loads Numba)."""
    from .modes import add_cli

    parser = argparse.ArgumentParser(prog="bearstudy")
    add_cli(parser.add_subparsers(dest="command", required=True))
    return parser


# ---------------------------------------------------------------------------- simulate
class _NoStart(RuntimeError):
    """The equilibrium start state could not be found (exit status 1)."""


def _simulate(args: argparse.Namespace) -> int:
    from .io import check_target, write_result
    from .settings import SolverSettings
    from .simulate import simulate

    values: dict[str, Any] = {name: spec.parse(name, getattr(args, name))
                              for name, spec in FIELDS.items() if getattr(args, name) is not None}
    values.update(_check_twice(values, _parse_set(args.set)))
    params = Params.from_dict(values, variant=args.variant)
    solver = {name: spec.parse(name, getattr(args, name))
              for name, spec in SOLVER_FIELDS.items() if getattr(args, name) is not None}
    if "h" in solver and solver.get("method", SOLVER_FIELDS["method"].default) != "rk4":
        raise ParameterError(f"--h {args.h} is invalid with --method {solver.get('method', 'dop853')}: h "
                             "is the step of method rk4; the adaptive methods choose their own steps "
                             "(limit them with --max-step)")
    settings = SolverSettings(**solver)
    settings.check_memory(params.Z)
    from .simulate import check_runnable, estimate_wall_time

    check_runnable(params, settings)  # certain to fail, or a defect without damping: before Numba loads
    from .ensemble import cli_options

    ensemble = cli_options(args)
    if ensemble is not None:
        return _simulate_ensemble(args, params, settings, ensemble)
    check_target(args.out)  # before the run: never a user's folder or file, never an unwritable place
    from .equilibrium import EquilibriumError  # Numba: only when a run starts
    from .validity import ValidityWarning, violations_of

    _announce_long_run(params, settings, estimate_wall_time)
    try:
        with warnings.catch_warnings():  # the validity lines are printed below, one line each
            warnings.simplefilter("ignore", ValidityWarning)
            ds = simulate(params, settings, progress=not args.no_progress)
    except EquilibriumError as exc:
        raise _NoStart(f"no equilibrium start: {' '.join(str(exc).split())}") from exc
    violations = violations_of(ds)
    failing = [v for v in violations if v.severity == "fail"]
    if failing:  # docs/model.md, validity envelope: not a result of the model; nothing is written
        raise _Invalid(f"outside the model's validity ({failing[0].bound}): {failing[0].text}; "
                       "nothing was written")
    for v in violations:
        print(f"bearstudy: warning: outside the model's validity ({v.bound}): {v.text}", file=sys.stderr)
    write_result(ds, args.out)  # a Ctrl-C from here on is reported as after the write (main)
    print(_headline(ds))
    print(f"wrote {args.out} ({ds.attrs['n_accepted']} steps, {ds.attrs['n_rhs']} RHS calls, "
          f"{ds.attrs['wall_time']:.2f} s)")
    return 0


def _simulate_ensemble(args: argparse.Namespace, params: Params, settings: Any,
                       options: dict[str, Any]) -> int:
    """``simulate --ensemble N``: N members in one process, one store (bearstudy.ensemble)."""
    from .ensemble import check_ensemble_memory, check_perturb, ensemble_text, simulate_ensemble
    from .io import check_target, write_result

    check_perturb(options["perturb"], params)  # every check before the target and the run
    check_ensemble_memory(settings, params.Z, options["members"])
    check_target(args.out)
    from .equilibrium import EquilibriumError

    try:
        ds = simulate_ensemble(params, settings, **options)
    except EquilibriumError as exc:
        raise _NoStart(f"no equilibrium start: {' '.join(str(exc).split())}") from exc
    write_result(ds, args.out)
    print(ensemble_text(ds))
    print(f"wrote {args.out} ({options['members']} members on {ds.attrs['ensemble_threads']} threads, "
          f"{int(ds.n_rhs.sum())} RHS calls, {ds.attrs['wall_time']:.2f} s)")
    return 0


class _Invalid(RuntimeError):
    """The run left a bound of the validity envelope that fails it (exit status 1)."""


def _check_twice(options: Mapping[str, Any], sets: Mapping[str, Any]) -> Mapping[str, Any]:
    """Refuse a parameter given both as --NAME and as --set NAME=... (one would win silently)."""
    for key in sets:
        if key in options:
            raise ParameterError(f"--set {key}={sets[key]!r} is invalid: {key} is also given as "
                                 f"--{key.replace('_', '-')} {options[key]!r}; allowed is one of the two")
    return sets


#: a run whose integration is estimated to take longer than this gets a line before it starts [s]
LONG_RUN = 60.0


def _announce_long_run(params, settings, estimate) -> None:
    """One line on stderr before a run estimated to take more than LONG_RUN seconds."""
    seconds = estimate(params, settings)
    if seconds > LONG_RUN:
        print(f"bearstudy: this run takes at least {_duration(seconds)} (estimated from its fewest "
              "steps; Ctrl-C stops it)", file=sys.stderr)


def _duration(seconds: float) -> str:
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 86400 * 2:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.3g} days"


# ---------------------------------------------------------------------------- show
def _headline(ds) -> str:
    import numpy as np

    lines = [ds.attrs.get("title", "bearstudy run")]
    lines.append(f"{'signal':<8}{'PTP':>12}{'RMS':>12}{'RM':>12}{'K':>10}   [m s-2]")
    for s in ds["signal"].values:
        v = {m: float(ds[m].sel(signal=s)) for m in ("ptp", "rms", "rm", "kurtosis")}
        lines.append(f"{s:<8}{v['ptp']:>12.4g}{v['rms']:>12.4g}{v['rm']:>12.4g}{v['kurtosis']:>10.3f}")
    def rate(x) -> str:  # Eqs 30, 32 divide by the pure-rolling speed: none without rotation
        return f"{float(x):.4g} %" if np.isfinite(float(x)) else "undefined (no rotation)"

    lines.append(f"roller slip rate (Eq 30): {rate(ds.roller_slip_rate)}   "
                 f"cage slip rate (Eq 32): {rate(ds.cage_slip_rate)}")
    lines.append(f"largest roller displacement: {float(ds.roller_displacement):.4g} m")
    if "film_min_loaded" in ds:  # a lubricated run (docs/model.md, lubricated contacts)
        lines.append(f"most loaded contact: minimum film {float(ds.film_min_loaded) * 1e6:.4g} um, "
                     f"Lambda {float(ds.lambda_loaded):.3g}")
        lines.append(f"roller slip in the load zone: {rate(ds.roller_slip_in_zone)}   "
                     f"outside it: {rate(ds.roller_slip_out_zone)}")
        lines.append(f"power: traction {float(ds.traction_power):.4g} W, "
                     f"rolling forces and drag {float(ds.drag_power):.4g} W")
    if "cage_land_film_force_mean" in ds:  # a lubricated land-guided cage
        lines.append(f"cage land film: force mean {float(ds.cage_land_film_force_mean):.4g} N, "
                     f"max {float(ds.cage_land_film_force_max):.4g} N; Couette moment "
                     f"{float(ds.cage_land_film_moment_mean):.4g} N m; "
                     f"power {float(ds.cage_land_power):.4g} W")
    return "\n".join(lines)


def _status_line(ds) -> str:
    """'status: ok', or when and why a run failed."""
    status = ds.attrs.get("status", "ok")
    if status == "ok":
        return "status: ok"
    t = float(ds.attrs.get("failure_time", float("nan")))
    n = ds.attrs.get("samples_before_failure", 0)
    return (f"status: {status} at t = {t:.6g} s, {n} of {ds.sizes.get('time', 0)} samples before it: "
            f"{ds.attrs.get('failure', '')}")


def _validity_line(ds) -> list[str]:
    """'validity: ok', or each bound of docs/model.md (validity envelope) the run crossed."""
    if "validity" not in ds.attrs:  # a store from before the check
        return []
    from .validity import violations_of

    found = violations_of(ds)
    return [f"validity: {ds.attrs['validity']}"] + [f"  {v.bound} ({v.severity}): {v.text}" for v in found]


def _settings_text(ds, counters: bool = True) -> str:
    keys = sorted(k for k in ds.attrs if k.startswith(("param_", "solver_")))
    rows = [f"  {k:<28} {ds.attrs[k]}" for k in keys]
    extra = ["variant", *(["n_accepted", "n_rejected", "n_rhs"] if counters else []), "wall_time",
             "bearstudy_version"]
    rows += [f"  {k:<28} {ds.attrs[k]}" for k in extra if k in ds.attrs]
    return "settings:\n" + "\n".join(rows)


def _study_text(ds) -> str:
    """A study store: its grid (dims and coords) and one row of metrics per grid point."""
    import json

    from .studies import STUDIES

    name = ds.attrs.get("study")
    what = f" ({STUDIES[name].description})" if name in STUDIES else ""
    lines = [ds.attrs.get("title", "bearstudy study"),
             f"study: {name}{what}, {ds.attrs.get('n_cases')} cases, bearstudy "
             f"{ds.attrs.get('bearstudy_version', '?')}"]
    grid = [d for d in ds["ptp"].dims if d != "signal"]
    lines.append("dims: " + ", ".join(f"{d} ({ds.sizes[d]})" for d in ds.dims))
    for d in grid:
        unit = ds[d].attrs.get("units", "")
        values = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in ds[d].values.tolist())
        lines.append(f"  {d}{f' [{unit}]' if unit else ''}: {values}")
    table = ds[["roller_slip_rate", "cage_slip_rate", "roller_displacement", "diverged"]]
    for m in ("ptp", "rms"):
        table[f"{m}_ax_o"] = ds[m].sel(signal="ax_o", drop=True)
    df = table.to_dataframe()[["ptp_ax_o", "rms_ax_o", "roller_slip_rate", "cage_slip_rate",
                               "roller_displacement", "diverged"]]
    df = df.rename(columns={"ptp_ax_o": "PTP ax_o [m s-2]", "rms_ax_o": "RMS ax_o [m s-2]",
                            "roller_slip_rate": "roller slip [%]", "cage_slip_rate": "cage slip [%]",
                            "roller_displacement": "roller disp. [m]"})
    lubricated = (("roller_slip_in_zone", "slip in zone [%]"),
                  ("roller_slip_out_zone", "slip out of zone [%]"),
                  ("film_min_loaded", "h_min [m]"), ("lambda_loaded", "Lambda"))
    for name, label in lubricated:
        if name in ds:  # a lubricated study (skidding, issue 19)
            df[label] = ds[name].to_dataframe()[name]
    failed = df.pop("diverged").astype(bool)
    text = df.map(lambda x: f"{x:.4g}").astype(object)
    text[failed] = "-"
    text["status"] = ["failed" if f else "ok" for f in failed]
    lines.append("metrics per case (a failed run has none):")
    lines.append(text.to_string())
    failures = json.loads(ds.attrs.get("failures", "{}"))
    for case, msg in failures.items():
        lines.append(f"failed: {case}: {msg}")
    return "\n".join(lines)


def _show(args: argparse.Namespace) -> int:
    from .io import ResultError, open_result

    # load=False: the time series stay on disk; verify: every file against its checksum
    ds = open_result(args.store, load=False, verify=True)
    try:
        small = ds[[v for v in ds.data_vars if "time" not in ds[v].dims]].load()
        if "n_cases" in ds.attrs:  # an aggregate of a study
            text = _study_text(small)
        elif "fault" in ds.dims and "verdict" in ds.attrs:  # bearstudy diagnose --out (issue 22)
            from .diagnose import table

            text = table(small)
        elif "member" in ds.dims:  # an ensemble (bearstudy.ensemble)
            from .ensemble import ensemble_text

            text = "\n".join([ensemble_text(small), _settings_text(ds, counters=False)]).rstrip()
        elif ds.attrs.get("status", "ok") != "ok":
            text = "\n".join([ds.attrs.get("title", "bearstudy run"), _status_line(ds),
                              _settings_text(ds, counters=False)])
        else:
            text = "\n".join([_headline(small), _status_line(ds), *_validity_line(ds), _settings_text(ds)])
            from .envelope import envelope_text

            envelope = envelope_text(small)
            if envelope:
                text += "\n" + envelope
    except Exception as exc:  # a store that opens but whose content is not what a run or study holds
        raise ResultError(f"{args.store}: not a complete bearstudy run or study "
                          f"({type(exc).__name__}: {' '.join(str(exc).split())})") from exc
    print(text)
    return 0


def _run(args: argparse.Namespace, extra: list[str]) -> int:
    if args.command == "simulate":
        return _simulate(args)
    if args.command == "show":
        return _show(args)
    if args.command == "diagnose":
        from .diagnose_cli import run as run_diagnose

        return run_diagnose(args)
    from .modes import run_cli

    margs = _modes_parser().parse_args(["modes", *extra])
    _parse_set(margs.set)  # the checks of simulate's --set: decimal literals, names, --variant
    return run_cli(margs)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status: 0, 1 (a solver fault, no start state, a
    failed write), 2 (bad input: a value, an output path, a store that is not a result)."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and args.command != "modes":
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    from .io import WRITTEN, ResultError, WriteError
    from .simulate import SimulationError

    WRITTEN.clear()  # the stores this command writes (a Ctrl-C after one is not "nothing written")
    try:
        return _run(args, extra)
    except WriteError as exc:
        if args.debug:
            raise
        print(f"bearstudy: error: {exc}", file=sys.stderr)
        return 1
    except (ParameterError, ResultError) as exc:
        if args.debug:
            raise
        print(f"bearstudy: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except (SimulationError, _NoStart, _Invalid) as exc:
        if args.debug:
            raise
        print(f"bearstudy: simulation failed: {_one_line(exc)}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader of stdout went away (| head): no message, no second error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # a file of the command (modes --csv, ...) could not be written or read
        if args.debug:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"bearstudy: error: {where}{exc.strerror or _one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # Ctrl-C: the run returns to Python every ~0.1 s (integrators.PAUSE_RHS)
        if args.debug:
            raise
        print(f"bearstudy: {_interrupted(exc, WRITTEN)}", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: still one line, the traceback with --debug
        if args.debug:
            raise
        print(f"bearstudy: internal error: {type(exc).__name__}: {_one_line(exc)} (run with --debug "
              "for the traceback, and please report it)", file=sys.stderr)
        return 1


def _interrupted(exc: KeyboardInterrupt, written: list[Any]) -> str:
    """The Ctrl-C line: the write's own message (io.Interrupted), else whether a store was put in
    place before the signal came (it can come after write_result's deferral ended, at any
    bytecode up to the exit)."""
    if str(exc):
        return str(exc)
    if written:
        return f"interrupted (Ctrl-C) after {', '.join(map(str, written))} was written"
    return "interrupted (Ctrl-C): nothing was written"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":
    sys.exit(main())
