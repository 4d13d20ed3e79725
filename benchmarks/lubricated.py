"""Cost and convergence of the lubricated variant (issue 19).

1. Cost per simulated second, lubricated against engineering, at the default accuracy (DOP853,
   rtol 1e-7), both in one process (goal: at most 2x), at 3000 r/min and 200 N, in wall time and
   in the thread's CPU time (which other processes on a shared machine do not inflate); and the
   lubricated run without the step-safe traction compliance (traction_relaxation = 0), to show
   what it saves.
2. Slip against tolerance for the lubricated variant: cage slip, roller slip in and out of the
   load zone at 1x, 10x, 100x tighter, against 1000x tighter.
3. (--per-call) The bare RHS per call at the states of a 10 ms run, lubricated against
   engineering, in the thread's CPU time (the best of 25 interleaved repeats): the per-call part
   of the cost ratio, without the integrator and the step count.
4. (--relaxation) Slip against the traction's numerical compliance tau_min
   (``traction_relaxation``: 20 us, the default, down to 0.2 us) at the default tolerance, with
   the steps it costs: whether the slip is the physics' or the safeguard's.

    python benchmarks/lubricated.py [--duration 0.1] [--speed 3000] [--load 10] [--relaxation]
"""

from __future__ import annotations

import argparse
import time

import bearstudy
from bearstudy import Params, SolverSettings
from bearstudy.simulate import integrate

SLIPS = ("cage_slip_rate", "roller_slip_in_zone", "roller_slip_out_zone")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=0.1, help="simulated time per case [s]")
    parser.add_argument("--speed", type=float, default=3000.0)
    parser.add_argument("--load", type=float, default=200.0)
    parser.add_argument("--no-convergence", action="store_true")
    parser.add_argument("--relaxation", action="store_true",
                        help="only the slip against traction_relaxation (item 3)")
    parser.add_argument("--oil-temperature", type=float, default=None)
    parser.add_argument("--per-call", action="store_true", help="only the bare RHS per call (item 3)")
    args = parser.parse_args()
    if args.per_call:
        per_call(args)
        return
    if args.relaxation:
        relaxation(args)
        return
    settings = SolverSettings(duration=args.duration, settle=0.0, sample_rate=20000)
    op = {"speed": args.speed, "load": args.load}
    for v in ("engineering", "lubricated"):  # load the numba cache outside the timing
        bearstudy.simulate(Params.from_dict(op, variant=v), duration=0.002, settle=0.0)
    cases = {"engineering": (op, "engineering"), "lubricated": (op, "lubricated"),
             "lubricated, traction_relaxation = 0": ({**op, "traction_relaxation": 0.0}, "lubricated")}
    rows = {}
    for name, (values, variant) in cases.items():
        P = Params.from_dict(values, variant=variant)
        start, cpu = time.perf_counter(), time.thread_time()
        try:
            _, _, stats = integrate(P, settings)
        except Exception as exc:  # a collapsed step is a result here
            print(f"| {name} | failed: {' '.join(str(exc).split())[:120]} |")
            continue
        wall, cpu = time.perf_counter() - start, time.thread_time() - cpu
        rows[name] = (stats["n_accepted"], stats["n_rejected"], stats["n_rhs"], wall / args.duration,
                      cpu / args.duration)
    print(f"\n| case ({args.duration:g} s, {args.speed:g} r/min, {args.load:g} N) | accepted | rejected "
          "| RHS calls | s per sim s | CPU s per sim s | mean step [us] | cost / engineering (wall) "
          "| cost / engineering (CPU) | RHS calls / engineering |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    eng = rows["engineering"]
    for name, (acc, rej, rhs, cost, cpu) in rows.items():
        step = args.duration / acc * 1e6
        print(f"| {name} | {acc} | {rej} | {rhs} | {cost:.2f} | {cpu:.2f} | {step:.2f} | "
              f"{cost / eng[3]:.2f} | {cpu / eng[4]:.2f} | {rhs / eng[2]:.2f} |")
    if args.no_convergence:
        return
    P = Params.from_dict(op, variant="lubricated")
    base = SolverSettings(duration=args.duration, settle=args.duration / 2, sample_rate=20000)
    ref = bearstudy.simulate(P, base.tighter(1000.0))
    print(f"\nslip against tolerance (lubricated, {args.duration:g} s, settle {args.duration / 2:g} s); "
          "reference 1000x tighter: " + ", ".join(f"{s} = {float(ref[s]):.5g} %" for s in SLIPS))
    print("\n| tolerance | steps | wall [s] | " + " | ".join(f"d {s} [% points]" for s in SLIPS) + " |")
    print("|---|---|---|" + "---|" * len(SLIPS))
    for factor in (1.0, 10.0, 100.0):
        t0 = time.perf_counter()
        ds = bearstudy.simulate(P, base.tighter(factor))
        wall = time.perf_counter() - t0
        diffs = " | ".join(f"{float(ds[s]) - float(ref[s]):+.2e}" for s in SLIPS)
        print(f"| {factor:g}x | {ds.attrs['n_accepted']} | {wall:.1f} | {diffs} |")


def per_call(args) -> None:
    import numpy as np
    from numba import njit

    from bearstudy import kernels as K

    @njit(cache=False)
    def loop(ys, p, n):
        out = np.empty(ys.shape[1])
        s = 0.0
        for _ in range(n):
            for i in range(ys.shape[0]):
                K.rhs(0.001 * i, ys[i], p, out)
                s += out[0]
        return s

    cases = {}
    for v in ("engineering", "lubricated"):
        P = Params.from_dict({"speed": args.speed, "load": args.load}, variant=v)
        _, ys, _ = integrate(P, SolverSettings(duration=0.01, settle=0.0, sample_rate=20000))
        cases[v] = (np.ascontiguousarray(ys), P.to_array())
        loop(*cases[v], 1)
    best = dict.fromkeys(cases, np.inf)
    for _ in range(25):
        for v, (ys, p) in cases.items():
            t0 = time.thread_time()
            loop(ys, p, 5)
            best[v] = min(best[v], (time.thread_time() - t0) / (5 * ys.shape[0]))
    print(f"\n| bare RHS ({args.speed:g} r/min, {args.load:g} N) | ns per call (CPU) | / engineering |")
    print("|---|---|---|")
    for v in cases:
        print(f"| {v} | {best[v] * 1e9:.0f} | {best[v] / best['engineering']:.2f} |")


def relaxation(args) -> None:
    op = {"speed": args.speed, "load": args.load}
    if args.oil_temperature is not None:
        op["oil_temperature"] = args.oil_temperature
    settings = SolverSettings(duration=args.duration, settle=args.duration / 2, sample_rate=20000)
    print(f"\nslip against traction_relaxation ({args.duration:g} s, settle {args.duration / 2:g} s, "
          f"{op})")
    print("\n| traction_relaxation [us] | steps | wall [s] | " + " | ".join(f"{s} [%]" for s in SLIPS) + " |")
    print("|---|---|---|" + "---|" * len(SLIPS))
    for tau in (2e-5, 2e-6, 6e-7, 2e-7):
        t0 = time.perf_counter()
        ds = bearstudy.simulate(Params.from_dict({**op, "traction_relaxation": tau}, variant="lubricated"),
                                settings)
        wall = time.perf_counter() - t0
        print(f"| {tau * 1e6:g} | {ds.attrs['n_accepted']} | {wall:.1f} | "
              + " | ".join(f"{float(ds[s]):.4g}" for s in SLIPS) + " |")


if __name__ == "__main__":
    main()
