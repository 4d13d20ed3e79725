"""Command line of bearstudy: simulate one operating point, or show a stored run or study.

Bad input exits with status 2 and one line naming the field, the value and the allowed range
(a traceback only with --debug); a solver fault or a start state that cannot be found exits with
status 1 and writes nothing.  Every option of ``bearstudy simulate`` is generated from the field
tables (``params.FIELDS``, ``settings.SOLVER_FIELDS``): their unit, long name, default and choices.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from importlib.metadata import version
from typing import Any

from .params import FIELDS, VARIANTS, Field, ParameterError, Params
from .settings import SOLVER_FIELDS

DESCRIPTION = ("The cylindrical roller bearing-pedestal model of Li et al.: simulate one operating "
               "point, or show a stored run or study.")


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


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    from .params import did_you_mean

    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"--set {item!r} is invalid: allowed is NAME=VALUE")
        key, value = item.split("=", 1)
        if key not in FIELDS:
            raise ParameterError(f"unknown parameter {key!r}{did_you_mean(key, FIELDS)}")
        out[key] = FIELDS[key].parse(key, value)
    return out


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
    show = sub.add_parser("show", help="print a stored run or study: status, metrics, settings",
                          description="Print what a store holds: a run's status, metrics and "
                                      "settings, or a study's grid and metric table.")
    show.add_argument("store", help="a zarr store written by bearstudy")
    return parser


# ---------------------------------------------------------------------------- simulate
class _NoStart(RuntimeError):
    """The equilibrium start state could not be found (exit status 1)."""


def _simulate(args: argparse.Namespace) -> int:
    from .io import write_result
    from .settings import SolverSettings
    from .simulate import simulate

    values: dict[str, Any] = {name: spec.parse(name, getattr(args, name))
                              for name, spec in FIELDS.items() if getattr(args, name) is not None}
    values.update(_parse_set(args.set))
    params = Params.from_dict(values, variant=args.variant)
    solver = {name: spec.parse(name, getattr(args, name))
              for name, spec in SOLVER_FIELDS.items() if getattr(args, name) is not None}
    settings = SolverSettings(**solver)
    from .equilibrium import EquilibriumError  # Numba: only when a run starts

    try:
        ds = simulate(params, settings, progress=not args.no_progress)
    except EquilibriumError as exc:
        raise _NoStart(f"no equilibrium start: {' '.join(str(exc).split())}") from exc
    write_result(ds, args.out)
    print(_headline(ds))
    print(f"wrote {args.out} ({ds.attrs['n_accepted']} steps, {ds.attrs['n_rhs']} RHS calls, "
          f"{ds.attrs['wall_time']:.2f} s)")
    return 0


# ---------------------------------------------------------------------------- show
def _headline(ds) -> str:
    lines = [ds.attrs.get("title", "bearstudy run")]
    lines.append(f"{'signal':<8}{'PTP':>12}{'RMS':>12}{'RM':>12}{'K':>10}   [m s-2]")
    for s in ds["signal"].values:
        v = {m: float(ds[m].sel(signal=s)) for m in ("ptp", "rms", "rm", "kurtosis")}
        lines.append(f"{s:<8}{v['ptp']:>12.4g}{v['rms']:>12.4g}{v['rm']:>12.4g}{v['kurtosis']:>10.3f}")
    lines.append(f"roller slip rate (Eq 30): {float(ds.roller_slip_rate):.4g} %   "
                 f"cage slip rate (Eq 32): {float(ds.cage_slip_rate):.4g} %")
    lines.append(f"largest roller displacement: {float(ds.roller_displacement):.4g} m")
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
    from .io import open_result

    ds = open_result(args.store, load=False)
    if "n_cases" in ds.attrs:  # an aggregate of a study
        print(_study_text(ds))
        return 0
    if ds.attrs.get("status", "ok") != "ok":
        print(ds.attrs.get("title", "bearstudy run"))
        print(_status_line(ds))
        print(_settings_text(ds, counters=False))
        return 0
    print(_headline(ds))
    print(_status_line(ds))
    print(_settings_text(ds))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from .io import ResultError
    from .simulate import SimulationError

    try:
        return _simulate(args) if args.command == "simulate" else _show(args)
    except (ParameterError, ResultError) as exc:
        if args.debug:
            raise
        print(f"bearstudy: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        if args.debug:
            raise
        print(f"bearstudy: simulation failed: {exc}", file=sys.stderr)
        return 1
    except _NoStart as exc:
        if args.debug:
            raise
        print(f"bearstudy: simulation failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C: the run returns to Python every ~0.1 s (integrators.PAUSE_RHS)
        if args.debug:
            raise
        print("bearstudy: interrupted (Ctrl-C): nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
