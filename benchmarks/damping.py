"""Numerical damping of the integrators at the model's contact and pocket modes (Markdown tables).

1. The key modes, found from the eigenvalues of the frozen-time Jacobian (``bearstudy.modes``) at
   the equilibrium start (t = 0, where Eq 26's sine load is zero) and at the first load peak.
2. For each method and tolerance: its mean step over a short run at the validation case (or
   ``--speed/--load``), |R(h lambda)| per step at each key mode, the amplitude it leaves after
   1 ms against the model's own exp(sigma 1 ms), and which modes it damps artificially
   (left < 0.5 where the model leaves > 0.9).
3. Decision (g): the collective cage-pocket mode's growth rate with the cage speed and with the
   roller's own speed in Eqs 14/20, from the eigenvalues and from time runs at a resolving
   setting and at the default one.
4. ``--figure PATH``: the Campbell diagram over the load x speed grid of config.yaml.

    python benchmarks/damping.py [--duration 0.02] [--variants consistent,paper] [--figure campbell.png]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

from bearstudy.modes import DEFAULT_SETTINGS, collective_pocket_growth, damping_table, key_modes
from bearstudy.params import Params


def _mode_name(row) -> str:
    pick = {"lowest": " (lowest)", "highest": " (highest)", "least_damped": ""}[row["pick"]]
    return f"{row['mode']}{pick} @{row['point']}"


def modes_table(params: Params) -> str:
    km = key_modes(params)
    km = km.assign(model_left=np.exp(km["growth_rate"] * 1e-3))
    rows = [f"| {r.point} | {r.label} ({r.pick.replace('_', ' ')}) | {r.frequency / 1e3:.2f} | "
            f"{r.growth_rate:.4g} | {r.model_left:.4f} |" for r in km.itertuples()]
    return "\n".join(["| point | mode | f [kHz] | sigma [1/s] | model: left after 1 ms |",
                      "|---|---|---|---|---|", *rows])


def _cell(r) -> str:
    """|R| per step ('1 - 4.4e-05' near 1) / amplitude left after 1 ms."""
    if np.isnan(r["R"]):
        return "failed"
    dev = r["R"] - 1.0
    R = f"{r['R']:.4f}" if abs(dev) >= 1e-2 else f"1 {'+' if dev > 0 else '-'} {abs(dev):.2g}"
    return f"{R} / {r['left']:.3g}"


def amplification_tables(out: pd.DataFrame) -> str:
    out = out.assign(name=out.apply(_mode_name, axis=1))
    names = list(dict.fromkeys(out["name"]))
    short = {n: f"M{i + 1}" for i, n in enumerate(names)}
    text = ["Modes: " + "; ".join(f"{short[n]} = {n} ({f / 1e3:.1f} kHz)" for n, f in
                                  out.groupby("name", sort=False)["frequency"].first().items()), ""]
    head = "| method | setting | mean h [us] | steps | " + " | ".join(
        f"{short[n]} \\|R\\| / left 1 ms" for n in names) + " | damps artificially |"
    text += [head, "|" + "---|" * (5 + len(names))]
    for (method, setting), g in out.groupby(["method", "setting"], sort=False):
        g = g.set_index("name")
        cells = [_cell(g.loc[n]) for n in names]
        damped = ", ".join(short[n] for n in names if g.loc[n, "artificial"]) or "none"
        grown = ", ".join(short[n] for n in names if g.loc[n, "amplifies"])
        damped += f"; amplifies {grown}" if grown else ""
        h = g["h_mean"].iloc[0]
        text.append(f"| {method} | {setting} | {h * 1e6:.3g} | {g['n_steps'].iloc[0]} | "
                    + " | ".join(cells) + f" | {damped} |")
    return "\n".join(text)


def growth_table(speed: float, load: float) -> str:
    rows = ["| slip speed in Eqs 14/20 | sigma at t = 0 | sigma at load peak | mean over a shaft period | "
            "measured (left after 1 / 5 ms), DOP853 max_step 1 us | "
            "left after 1 / 5 ms, DOP853 default (mean h) |",
            "|---|---|---|---|---|---|"]
    for slip in ("cage", "roller"):
        P = Params(speed=speed, load=load, slip_speed=slip)
        g = collective_pocket_growth(P)
        d = collective_pocket_growth(P, amplitude=1e-8, solver={"method": "dop853"})
        rows.append(f"| {slip} | {g['at_start']:+.3g} | {g['at_peak']:+.3g} | {g['frozen_mean']:+.3g} | "
                    f"{g['measured']:+.3g} ({g['left_1ms']:.4f} / {g['left_5ms']:.4f}) | "
                    f"{d['left_1ms']:.2g} / {d['left_5ms']:.2g} ({d['h_mean'] * 1e6:.2g} us) |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.02, help="run length for the mean step [s]")
    ap.add_argument("--variants", default="consistent,paper")
    ap.add_argument("--speed", type=float, default=3000.0)
    ap.add_argument("--load", type=float, default=20.0)
    ap.add_argument("--figure", default=None, help="write the Campbell diagram here (PNG)")
    args = ap.parse_args()
    start = time.perf_counter()
    variants = args.variants.split(",")
    out = damping_table(variants, duration=args.duration, settings=DEFAULT_SETTINGS,
                        speed=args.speed, load=args.load)
    for variant in variants:
        print(f"\n### {variant} variant, {args.speed:g} r/min, {args.load:g} N: key modes (frozen time)\n")
        print(modes_table(Params.from_dict({"speed": args.speed, "load": args.load}, variant=variant)))
        print(f"\n### {variant} variant: amplification per step at the mean step of a "
              f"{args.duration:g} s run, and the amplitude left after 1 ms\n")
        print(amplification_tables(out[out["variant"] == variant]))
    print("\n### (g) growth rate [1/s] of the collective cage-pocket mode, consistent model otherwise\n")
    print(growth_table(args.speed, args.load))
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        from bearstudy.modes import campbell
        from bearstudy.plots_modes import campbell_figure

        speeds = np.linspace(1000, 6000, 11)
        sets = {f"{load:g} N": campbell(speeds, load=load, progress=True) for load in (5, 10, 20, 50, 100)}
        campbell_figure(sets).savefig(args.figure, dpi=130)
        print(f"\nwrote {args.figure}")
    print(f"\n(total wall {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
