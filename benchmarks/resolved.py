"""Cost of a resolved run: each method at settings that might resolve the 124.6 kHz collective
cage-pocket mode, at the validation case (issue 11; the resolution check of issue 13).

For each setting: the mean step of a quiet run from the equilibrium start, RHS calls and wall
time per simulated second (best of ``--repeat``), and what the method does to the collective
pocket mode at its mean step h: |R(h lambda)| per step (``bearstudy.modes.amplification``), so
a numerical growth-rate error ln|R|/h - sigma [s-1] on top of the model's own rate sigma
(negative: the integrator damps the mode, positive: it amplifies it).  A setting *resolves* the
mode when that error changes the mode's amplitude by at most 5 % over a 2.5 s ablation run
(|error| <= 0.02 s-1), at the start and at the first load peak.  The cheapest resolving setting
(least wall per simulated second) is named at the end.

    python benchmarks/resolved.py [--duration 0.02] [--repeat 2] [--variant consistent]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from bearstudy import Params, SimulationError, SolverSettings
from bearstudy import modes as M
from bearstudy.simulate import integrate

RUN = 2.5  # s: an ablation run (issue 13)
TOLERANCE = 0.05  # resolved: the integrator changes the mode's amplitude by <= 5 % over RUN

#: (method, label, SolverSettings overrides): the candidates of issue 11 and their neighbours
SETTINGS = (
    ("dop853", "rtol 1e-7 (default)", {}),
    ("dop853", "max_step 2 us", {"max_step": 2e-6}),
    ("dop853", "max_step 1.5 us", {"max_step": 1.5e-6}),
    ("dop853", "max_step 1.25 us", {"max_step": 1.25e-6}),
    ("dop853", "max_step 1 us", {"max_step": 1e-6}),
    ("dop853", "10x tighter", {"tighter": 10}),
    ("dop853", "100x tighter", {"tighter": 100}),
    ("dp54", "100x tighter", {"tighter": 100}),
    ("dp54", "1000x tighter", {"tighter": 1000}),
    ("dp54", "max_step 0.5 us", {"max_step": 5e-7}),
    ("rk4", "h = 0.2 us", {"h": 2e-7}),
    ("rk4", "h = 0.11 us", {"h": 1.1e-7}),
    ("rk4", "h = 0.08 us", {"h": 8e-8}),
)


def settings_for(base: SolverSettings, method: str, changes: dict) -> SolverSettings:
    changes = dict(changes)
    factor = changes.pop("tighter", 1)
    s = replace(base, method=method, **changes)
    return s.tighter(factor) if factor != 1 and method != "rk4" else s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.02, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=2, help="runs per setting, the best wall is kept")
    ap.add_argument("--variant", default="consistent")
    args = ap.parse_args()
    params = Params.from_dict({}, variant=args.variant)
    km = M.key_modes(params)
    pocket = km[km["label"] == "pocket (collective)"].reset_index(drop=True)
    lam = pocket["eigenvalue"].to_numpy()
    sigma = pocket["growth_rate"].to_numpy()
    f = pocket["frequency"].iloc[0]
    base = SolverSettings(duration=args.duration, settle=0.0, sample_rate=20000.0)
    print(f"validation case ({args.variant}), collective pocket mode {f / 1e3:.1f} kHz "
          f"(start and load peak: growth {', '.join(f'{g:.3g}' for g in pocket['growth_rate'])} s-1); "
          f"{args.duration:g} s runs, best of {args.repeat}")
    print(f"{'method':<8}{'setting':<22}{'h_mean [us]':>12}{'RHS/sim-s':>12}{'s/sim-s':>9}{'x default':>10}"
          f"{'1-|R|':>11}{'rate err':>11}  resolves")
    rows = []
    for method, label, changes in SETTINGS:
        s = settings_for(base, method, changes)
        walls, stats = [], None
        try:
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                _, _, stats = integrate(params, s)
                walls.append(time.perf_counter() - t0)
        except SimulationError as err:
            print(f"{method:<8}{label:<22}  fails: {err}")
            continue
        h = args.duration / stats["n_accepted"]
        R = M.amplification(method, h, lam)
        err = np.log(R) / h - sigma  # numerical growth-rate error [s-1]
        worst = float(err[np.argmax(np.abs(err))])
        resolves = bool(abs(worst) * RUN <= TOLERANCE)
        rows.append({"method": method, "setting": label, "h": h, "rhs": stats["n_rhs"] / args.duration,
                     "wall": min(walls) / args.duration, "R": float(np.max(R)), "err": worst,
                     "resolves": resolves})
    default = rows[0]["wall"]
    for r in rows:
        one_minus = 1 - r["R"]
        print(f"{r['method']:<8}{r['setting']:<22}{r['h'] * 1e6:>12.3f}{r['rhs']:>12.3g}{r['wall']:>9.2f}"
              f"{r['wall'] / default:>10.1f}{one_minus:>11.2e}{r['err']:>11.3g}  "
              f"{'yes' if r['resolves'] else 'no'}")
    ok = [r for r in rows if r["resolves"]]
    if ok:
        best = min(ok, key=lambda r: r["wall"])
        by_rhs = min(ok, key=lambda r: r["rhs"])
        print(f"\ncheapest resolving setting: {best['method']} {best['setting']} "
              f"({best['wall']:.2f} s per simulated second, {best['wall'] / default:.1f}x the default; "
              f"fewest RHS calls: {by_rhs['method']} {by_rhs['setting']})")
    print("1-|R|: the mode's amplitude lost per step (the model's own decay included); rate err: "
          "ln|R|/h - sigma [s-1], the worse of start and load peak; resolves: |rate err| x "
          f"{RUN:g} s <= {TOLERANCE:.0%}")
    if not math.isfinite(default):
        raise SystemExit("the default setting did not run")


if __name__ == "__main__":
    main()
