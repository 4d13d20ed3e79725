"""Convergence of the validation metrics (Sect 3: 3000 r/min, 20 N, 1 g) with the tolerances.

For each method, at its default tolerances and 10x / 100x tighter, prints the metrics and their
deviation from a reference run (DOP853, 1000x tighter than the default), the work, and the PTP's
sensitivity to the sampling phase (PTP of the same dense solution sampled at 20 kHz shifted by
fractions of a sample period).

    python benchmarks/convergence.py [--duration 1.0] [--settle 0.2] [--methods dop853,dp54,rk4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bearstudy import Params, SolverSettings
from bearstudy import metrics as M
from bearstudy.dataset import build_dataset
from bearstudy.simulate import integrate

KEYS = ("ptp_x", "ptp_y", "rms_x", "rms_y", "roller_slip", "cage_slip")


def run(params, settings):
    t0 = time.perf_counter()
    times, states, stats = integrate(params, settings)
    wall = time.perf_counter() - t0
    ds = build_dataset(params, settings, times, states, stats)
    m = {"ptp_x": float(ds.ptp.sel(signal="ax_o")), "ptp_y": float(ds.ptp.sel(signal="ay_o")),
         "rms_x": float(ds.rms.sel(signal="ax_o")), "rms_y": float(ds.rms.sel(signal="ay_o")),
         "roller_slip": float(ds.roller_slip_rate), "cage_slip": float(ds.cage_slip_rate)}
    return m, stats, wall


def phase_sensitivity(params, settings, n_phase=8):
    """PTP of a_xo sampled at 20 kHz with the sampling grid shifted by k/n_phase periods."""
    from dataclasses import replace

    fine = replace(settings, sample_rate=settings.sample_rate * n_phase)
    times, states, stats = integrate(params, fine)
    ds = build_dataset(params, fine, times, states, stats)
    ax = ds.ax_o.values
    ptps = [M.ptp(ax[k::n_phase]) for k in range(n_phase)]
    return float(np.min(ptps)), float(np.max(ptps)), float(M.ptp(ax))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--settle", type=float, default=0.2)
    ap.add_argument("--methods", default="dop853,dp54,rk4")
    ap.add_argument("--factors", default="1,10,100")
    args = ap.parse_args()
    params = Params()
    base = SolverSettings(duration=args.duration, settle=args.settle)
    ref_settings = base.tighter(1000.0)
    ref, ref_stats, ref_wall = run(params, ref_settings)
    print(f"reference: dop853 rtol={ref_settings.rtol:.1e}  steps={ref_stats['n_accepted']}  "
          f"wall={ref_wall:.1f}s")
    print("  " + "  ".join(f"{k}={ref[k]:.6g}" for k in KEYS))
    head = f"{'method':<8}{'tighter':>8}{'rtol':>9}{'steps':>10}{'rhs':>11}{'wall s':>8}" + "".join(
        f"{'d' + k + ' %':>13}" for k in KEYS)
    print(head)
    for method in args.methods.split(","):
        for factor in (float(f) for f in args.factors.split(",")):
            from dataclasses import replace

            s = replace(base, method=method).tighter(factor)
            if method == "rk4" and factor > 10:
                continue
            m, stats, wall = run(params, s)
            dev = [100 * (m[k] - ref[k]) / abs(ref[k]) for k in KEYS]
            tol = f"{s.h:.2e}" if method == "rk4" else f"{s.rtol:.1e}"
            print(f"{method:<8}{factor:>8g}{tol:>9}{stats['n_accepted']:>10}{stats['n_rhs']:>11}"
                  f"{wall:>8.1f}" + "".join(f"{d:>13.3f}" for d in dev))
    lo, hi, fine = phase_sensitivity(params, base)
    print(f"PTP(a_xo) at 20 kHz over 8 sampling phases: {lo:.5g} .. {hi:.5g} m/s2 "
          f"(spread {100 * (hi - lo) / hi:.2f} %); at 160 kHz: {fine:.5g} m/s2")


if __name__ == "__main__":
    main()
