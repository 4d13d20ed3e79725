"""Cost of the engineering bearing: contact damping on and off, and defect runs against the
healthy run, at the default accuracy (DOP853, rtol 1e-7), all in one process so that the ratios
compare like with like.  Prints a Markdown table.

    python benchmarks/engineering.py [--duration 0.2]
"""

from __future__ import annotations

import argparse
import time

import bearstudy
from bearstudy import Params, SolverSettings
from bearstudy.simulate import integrate

CASES = {
    "consistent, sine 20 N (the paper's load)": ({"load": 20.0}, "consistent"),
    "consistent, constant 200 N": ({"load": 200.0, "load_mode": "constant"}, "consistent"),
    "engineering, no damping": ({"load": 200.0, "contact_damping": 0.0, "pocket_damping": 0.0},
                                "engineering"),
    "engineering (damping 0.1)": ({"load": 200.0}, "engineering"),
    "engineering + outer defect": ({"load": 200.0, "defect": "outer"}, "engineering"),
    "engineering + inner defect": ({"load": 200.0, "defect": "inner"}, "engineering"),
    "engineering + roller defect": ({"load": 200.0, "defect": "roller"}, "engineering"),
}
DEFECT = {"defect_width": 1e-3, "defect_depth": 5e-5}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=0.2, help="simulated time per case [s]")
    args = parser.parse_args()
    settings = SolverSettings(duration=args.duration, settle=0.0, sample_rate=20000)
    bearstudy.simulate(duration=0.002, settle=0.0)  # load the numba cache outside the timing
    rows = []
    for name, (values, variant) in CASES.items():
        extra = DEFECT if "defect" in values else {}
        P = Params.from_dict({**values, **extra}, variant=variant)
        start = time.perf_counter()
        _, _, stats = integrate(P, settings)
        wall = time.perf_counter() - start
        rows.append((name, stats["n_accepted"], stats["n_rejected"], stats["n_rhs"],
                     stats["wall_time_integrate"] / args.duration, wall / args.duration))
    base = {r[0]: r for r in rows}
    healthy = base["engineering (damping 0.1)"]
    print(f"| case ({args.duration:g} s each) | accepted | rejected | RHS calls | integration s per sim s "
          "| total s per sim s | mean step [us] | cost / healthy engineering |")
    print("|---|---|---|---|---|---|---|---|")
    for name, acc, rej, rhs, integ, total in rows:
        print(f"| {name} | {acc} | {rej} | {rhs} | {integ:.2f} | {total:.2f} | "
              f"{args.duration / acc * 1e6:.2f} | {rhs / healthy[3]:.2f} (RHS calls) |")


if __name__ == "__main__":
    main()
