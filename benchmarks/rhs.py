"""Cost of one RHS call over a run's states, today's kernel against the kernel before issue 23.

For each variant: the states of a 20 ms run (the equilibrium start, the default solver), then,
interleaved in this one process, ``--repeat`` times a jitted loop of ``--calls`` RHS calls cycling
over those states, for

* ``old``: the RHS before issue 23, frozen in ``benchmarks/rhs_baseline`` (commit 5f61706);
* ``general``: today's body with every switch read from ``p`` (the path of a defect, a cage body
  or the lubricated contacts): the levers of the functions (``bearstudy.elementary``'s sin/cos
  and x^(10/9), no libm call), the laws written with selects and the scratch layout, without
  vectorisation;
* ``rhs``: ``kernels.rhs``, the default: for a plain bearing (paper, consistent, engineering) the
  roller loop without the defect and extras code, which LLVM vectorises.

Times are the thread's CPU time (``time.thread_time``), best of ``--repeat``; ratios are against
``old`` measured in the same command.  ``diff``: max |new - old| / max |old| of dy/dt over the
states (rounding: elementary's functions are within 2 ulp of the exact ones).

The second table (``--rounding``) shows what the new rounding moves in a run: the validation
metrics (Sect 3: 3000 r/min, 20 N, 1 g) of a run with the old RHS and one with today's, both at
the default tolerances, beside the integrator's own error there (today's RHS at the default
against 100x tighter tolerances).  The change of RHS is acceptable where the first is far below
the second (issue 23).

    python benchmarks/rhs.py [--repeat 7] [--calls 50000] [--only consistent,paper] [--rounding]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.rhs_baseline import kernels as OLD  # noqa: E402

from bearstudy import Params, SolverSettings  # noqa: E402
from bearstudy import kernels as K  # noqa: E402
from bearstudy.simulate import integrate  # noqa: E402

#: the variants timed: name, Params overrides
CASES = (
    ("consistent", {}),
    ("paper", {"variant": "paper"}),
    ("engineering", {"variant": "engineering"}),
    ("outer defect", {"variant": "engineering", "defect": "outer"}),
    ("lubricated", {"variant": "lubricated"}),
    ("cage outer land", {"variant": "engineering", "cage_guidance": "outer_land",
                         "pocket_clearance": 2e-4, "cage_clearance": 5e-5}),
)


@njit(error_model="numpy")
def _general(t, y, p, dydt):
    K._rhs(t, y, p, dydt, True, True, True)


@njit
def _loop(rhs, p, states, out, n):
    for k in range(n):
        rhs(1e-3, states[k % states.shape[0]], p, out)


def time_per_call(rhs, p, states, out, n):
    _loop(rhs, p, states, out, 10)
    t0 = time.thread_time()
    _loop(rhs, p, states, out, n)
    return (time.thread_time() - t0) / n


def row(name, over, repeat, n):
    params = Params.from_dict(over)
    p = params.to_array()
    _, states, _ = integrate(params, SolverSettings(duration=0.02, settle=0.0))
    states = np.ascontiguousarray(states)
    kernels = {"old": OLD.rhs, "general": _general, "rhs": K.rhs}
    outs = {label: np.empty(states.shape[1]) for label in kernels}
    diff = dict.fromkeys(kernels, 0.0)
    for y in states:
        for label, f in kernels.items():
            f(1e-3, y, p, outs[label])
        scale = np.max(np.abs(outs["old"]))
        for label in kernels:
            diff[label] = max(diff[label], float(np.max(np.abs(outs[label] - outs["old"]))) / scale)
    best = dict.fromkeys(kernels, np.inf)
    for _ in range(repeat):
        for label, f in kernels.items():
            best[label] = min(best[label], time_per_call(f, p, states, outs[label], n))
    return best, diff


def _metrics(params, settings, rhs):
    """The validation metrics of one run with ``rhs`` in place of ``kernels.rhs``."""
    from bearstudy.dataset import build_dataset

    kept = K.rhs
    K.rhs = rhs  # simulate.integrate looks the RHS up in the module at call time
    try:
        times, states, stats = integrate(params, settings)
    finally:
        K.rhs = kept
    ds = build_dataset(params, settings, times, states, stats)
    return {"ptp_x": float(ds.ptp.sel(signal="ax_o")), "ptp_y": float(ds.ptp.sel(signal="ay_o")),
            "rms_x": float(ds.rms.sel(signal="ax_o")), "rms_y": float(ds.rms.sel(signal="ay_o")),
            "roller_slip": float(ds.roller_slip_rate), "cage_slip": float(ds.cage_slip_rate),
            "steps": stats["n_accepted"]}


def rounding_table(duration=1.0, settle=0.2) -> None:
    """The rounding's move of the metrics against the integrator's own error."""
    print(f"\nValidation metrics, {duration} s from the equilibrium start ({settle} s settled), DOP853:"
          " |new - old| (both at the default tolerances) against |default - 100x tighter| (new)")
    keys = ("ptp_x", "ptp_y", "rms_x", "rms_y", "roller_slip", "cage_slip")
    print(f"{'variant':<12}{'metric':<13}{'old':>12}{'new':>12}{'tight':>12}{'rounding %':>12}"
          f"{'solver new %':>13}{'solver old %':>13}")
    for name, over in CASES[:3]:
        params = Params.from_dict(over)
        base = SolverSettings(duration=duration, settle=settle)
        old = _metrics(params, base, OLD.rhs)
        new = _metrics(params, base, K.rhs)
        tight = _metrics(params, base.tighter(100), K.rhs)
        for key in keys:
            r = 100 * abs(new[key] - old[key]) / abs(tight[key])
            e = 100 * abs(new[key] - tight[key]) / abs(tight[key])
            e_old = 100 * abs(old[key] - tight[key]) / abs(tight[key])
            print(f"{name:<12}{key:<13}{old[key]:>12.5g}{new[key]:>12.5g}{tight[key]:>12.5g}"
                  f"{r:>12.2g}{e:>13.2g}{e_old:>13.2g}")
        print(f"{name:<12}{'steps':<13}{old['steps']:>12}{new['steps']:>12}{tight['steps']:>12}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--calls", type=int, default=50_000)
    ap.add_argument("--only", help="comma-separated variant names of the table")
    ap.add_argument("--rounding", action="store_true", help="only the rounding table")
    args = ap.parse_args()
    if args.rounding:
        rounding_table()
        return
    only = None if args.only is None else set(args.only.split(","))
    print(f"RHS per call over the states of a 20 ms run, interleaved in one process, best of "
          f"{args.repeat} x {args.calls} calls, thread CPU time; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'variant':<16}{'old ns':>8}{'general':>8}{'rhs':>8}"
          f"{'general/old':>12}{'rhs/old':>9}{'diff rhs':>10}")
    for name, over in CASES:
        if only is not None and name not in only:
            continue
        best, diff = row(name, over, args.repeat, args.calls)
        o = best["old"]
        print(f"{name:<16}{o * 1e9:>8.0f}{best['general'] * 1e9:>8.0f}{best['rhs'] * 1e9:>8.0f}"
              f"{best['general'] / o:>12.3f}{best['rhs'] / o:>9.3f}{diff['rhs']:>10.1e}")


if __name__ == "__main__":
    main()
