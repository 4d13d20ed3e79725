"""Speed of the RHS and the integrators at the validation case (3000 r/min, 20 N, 1 g).

Prints, for each method at the default tolerances and 100x tighter: wall time per simulated
second, steps, RHS calls, the integrator's own share of the time, and the metric errors against
a converged run; then the ratio against scipy.integrate.solve_ivp (RK45, same tolerances) with
a NumPy RHS and with the jitted RHS on a short horizon; then the time from process start to the
first integration step with numba's cache warm.

    python benchmarks/speed.py [--duration 0.5] [--settle 0.1]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from bearstudy import Params, SolverSettings
from bearstudy import kernels as K
from bearstudy.dataset import build_dataset
from bearstudy.equilibrium import equilibrium_state
from bearstudy.simulate import integrate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import Reference  # noqa: E402  (the tests' NumPy reference RHS)


@njit
def _rhs_loop(p, y, out, n):
    for _ in range(n):
        K.rhs(0.0, y, p, out)


def ns_per_rhs(p, y, n=200_000):
    """Seconds per RHS call inside jitted code (no Python call overhead)."""
    out = np.empty_like(y)
    _rhs_loop(p, y, out, 10)
    t0 = time.perf_counter()
    _rhs_loop(p, y, out, n)
    return (time.perf_counter() - t0) / n


def metrics(params, settings):
    t0 = time.perf_counter()
    times, states, stats = integrate(params, settings)
    wall = time.perf_counter() - t0
    ds = build_dataset(params, settings, times, states, stats)
    m = np.array([float(ds.ptp.sel(signal="ax_o")), float(ds.rms.sel(signal="ax_o")),
                  float(ds.roller_slip_rate), float(ds.cage_slip_rate)])
    return m, stats, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--settle", type=float, default=0.1)
    ap.add_argument("--scipy-horizon", type=float, default=2e-3)
    args = ap.parse_args()
    params = Params()
    p = params.to_array()
    y0 = equilibrium_state(params)
    rhs_s = ns_per_rhs(p, y0)
    base = SolverSettings(duration=args.duration, settle=args.settle)
    ref_m, _, _ = metrics(params, base.tighter(1000))
    rows = []
    for method in ("dop853", "dp54", "rk4"):
        for factor in (1, 100):
            if method == "rk4" and factor > 1:
                continue
            s = replace(base, method=method).tighter(factor)
            m, stats, wall = metrics(params, s)
            err = 100 * (m - ref_m) / np.abs(ref_m)
            rows.append((method, factor, wall / args.duration, stats, err, wall))
    hdr = (f"{'method':<8}{'tol':>5}{'s/sim-s':>9}{'steps':>10}{'rhs calls':>11}"
           f"{'overhead':>10}{'dPTP%':>8}{'dRMS%':>8}{'dslip_r%':>9}{'dslip_c%':>9}")
    print(f"bare RHS: {rhs_s * 1e9:.0f} ns per call inside jitted code")
    print(hdr)
    for method, factor, s_per, stats, err, _wall in rows:
        own = stats["wall_time_integrate"] / (stats["n_rhs"] * rhs_s)
        print(f"{method:<8}{'x' + str(factor):>5}{s_per:>9.2f}{stats['n_accepted']:>10}"
              f"{stats['n_rhs']:>11}{own:>10.2f}" + "".join(f"{e:>8.2f}" if i < 2 else f"{e:>9.2f}"
                                                             for i, e in enumerate(err)))
    print("overhead = integration wall / (RHS calls x bare RHS time); 1.00: the integrator costs nothing")
    # scipy comparison on a short horizon, same tolerances, RK45
    T = args.scipy_horizon
    s = replace(base, method="dp54", duration=T, settle=0.0, sample_rate=20000)
    atol, rtol = s.tolerances(params.Z)
    ours_t = []
    for _ in range(3):
        t0 = time.perf_counter()
        integrate(params, s, y0=y0)
        ours_t.append(time.perf_counter() - t0)
    ours = min(ours_t)
    ref = Reference(params)
    t0 = time.perf_counter()
    r_np = solve_ivp(ref.rhs, (0, T), y0, method="RK45", rtol=s.rtol, atol=atol)
    t_np = time.perf_counter() - t0
    t0 = time.perf_counter()
    r_jit = solve_ivp(lambda t, y: K.rhs_numpy_call(t, y, p), (0, T), y0, method="RK45",
                      rtol=s.rtol, atol=atol)
    t_jit = time.perf_counter() - t0
    print(f"\nscipy solve_ivp RK45 over {T * 1e3:g} ms, rtol {s.rtol:g} (ours: dp54, same tolerances;"
          " scipy's rtol also applies to the angles)")
    print(f"  ours            {ours:8.3f} s  1.0x")
    print(f"  scipy + NumPy   {t_np:8.3f} s  {t_np / ours:6.0f}x slower  ({r_np.nfev} RHS calls)")
    print(f"  scipy + jitted  {t_jit:8.3f} s  {t_jit / ours:6.0f}x slower  ({r_jit.nfev} RHS calls)")
    # time to first step with a warm cache, in a fresh process
    code = ("import time; t0 = time.perf_counter(); import bearstudy; "
            "from bearstudy.simulate import integrate; from bearstudy import Params, SolverSettings; "
            "integrate(Params(), SolverSettings(duration=1e-4, settle=0.0, sample_rate=1e5)); "
            "print(time.perf_counter() - t0)")
    subprocess.run([sys.executable, "-c", code], capture_output=True)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    total = time.perf_counter() - t0
    print(f"\nwarm cache: fresh process to first integrated 0.1 ms: {total:.2f} s "
          f"(inside Python: {float(out.stdout.strip()):.2f} s)")


if __name__ == "__main__":
    main()
