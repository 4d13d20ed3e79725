"""Command line: ``bearstudy simulate`` and ``bearstudy show``.

Bad input exits with status 2 and one line naming the field, the value and the allowed range
(a traceback only with --debug); a solver fault exits with status 1 and writes nothing.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from .params import FIELDS, VARIANTS, ParameterError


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


def _settings_text(ds) -> str:
    keys = sorted(k for k in ds.attrs if k.startswith(("param_", "solver_")))
    rows = [f"  {k:<28} {ds.attrs[k]}" for k in keys]
    extra = ["variant", "n_accepted", "n_rejected", "n_rhs", "wall_time", "bearstudy_version"]
    rows += [f"  {k:<28} {ds.attrs[k]}" for k in extra if k in ds.attrs]
    return "settings:\n" + "\n".join(rows)


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"--set {item!r} is invalid: allowed is NAME=VALUE")
        key, value = item.split("=", 1)
        spec = FIELDS.get(key)
        if spec is not None and spec.choices is not None:
            if set(spec.choices) == {False, True}:
                if value.lower() not in ("true", "false", "1", "0"):
                    raise ParameterError(f"{key} = {value!r} is invalid: allowed is true or false")
                out[key] = value.lower() in ("true", "1")
            else:
                out[key] = value
        else:
            try:
                out[key] = float(value)
            except ValueError:
                raise ParameterError(f"{key} = {value!r} is invalid: allowed is a number") from None
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bearstudy", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate", help="simulate one operating point and store it as zarr",
                         description="Simulate one operating point; print the headline metrics.")
    sim.add_argument("--speed", type=float, default=3000.0, help="shaft speed n [r/min] (3000)")
    sim.add_argument("--load", type=float, default=20.0, help="load amplitude F_a [N] (20)")
    sim.add_argument("--gravity", type=float, default=1.0, help="gravity [multiples of g0] (1)")
    sim.add_argument("--m-in", type=float, default=None, help="shaft + inner ring mass [kg] (7.25)")
    sim.add_argument("--m-out", type=float, default=None, help="outer ring + pedestal mass [kg] (6.97)")
    sim.add_argument("--load-mode", choices=("sine", "constant"), default="sine",
                     help="Eq 26 sine load, or a constant load (sine)")
    sim.add_argument("--variant", choices=tuple(VARIANTS), default="consistent",
                     help="model variant: consistent, or the paper as printed (consistent)")
    sim.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="any other model parameter, e.g. --set mu_c=0.001 (repeatable)")
    sim.add_argument("--duration", type=float, default=1.0, help="simulated time [s] (1.0)")
    sim.add_argument("--settle", type=float, default=0.2, help="settling time not sampled [s] (0.2)")
    sim.add_argument("--sample-rate", type=float, default=20000.0, help="output rate [Hz] (20000)")
    sim.add_argument("--method", choices=("rk4", "dp54", "dop853"), default="dop853",
                     help="integrator (dop853)")
    sim.add_argument("--rtol", type=float, default=None, help="relative tolerance")
    sim.add_argument("--atol-scale", type=float, default=None,
                     help="factor on every group's absolute tolerance (1)")
    sim.add_argument("--h", type=float, default=None, help="RK4 step size [s]")
    sim.add_argument("--max-steps", type=int, default=None,
                     help="step budget: past it the run fails with exit status 1")
    sim.add_argument("--initial", choices=("equilibrium", "zero"), default="equilibrium",
                     help="initial state (equilibrium)")
    sim.add_argument("--out", required=True, help="output zarr store")
    sim.add_argument("--no-progress", action="store_true", help="no progress bar")
    show = sub.add_parser("show", help="print the metrics and settings of a stored run",
                          description="Print the metrics and settings of a stored run.")
    show.add_argument("store", help="a zarr store written by bearstudy")
    return parser


def _simulate(args: argparse.Namespace) -> int:
    from .io import write_result
    from .settings import SolverSettings
    from .simulate import simulate

    values: dict[str, Any] = {"speed": args.speed, "load": args.load, "gravity": args.gravity,
                              "load_mode": args.load_mode, "variant": args.variant}
    if args.m_in is not None:
        values["m_in"] = args.m_in
    if args.m_out is not None:
        values["m_out"] = args.m_out
    values.update(_parse_set(args.set))
    from .params import Params

    params = Params.from_dict(values)
    solver: dict[str, Any] = {"duration": args.duration, "settle": args.settle,
                              "sample_rate": args.sample_rate, "method": args.method,
                              "initial": args.initial}
    for key in ("rtol", "atol_scale", "h", "max_steps"):
        if getattr(args, key) is not None:
            solver[key] = getattr(args, key)
    settings = SolverSettings(**solver)
    ds = simulate(params, settings, progress=not args.no_progress)
    write_result(ds, args.out)
    print(_headline(ds))
    print(f"wrote {args.out} ({ds.attrs['n_accepted']} steps, {ds.attrs['n_rhs']} RHS calls, "
          f"{ds.attrs['wall_time']:.2f} s)")
    return 0


def _show(args: argparse.Namespace) -> int:
    from .io import open_result

    ds = open_result(args.store, load=False)
    print(_headline(ds))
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


if __name__ == "__main__":
    sys.exit(main())
