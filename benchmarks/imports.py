"""Start-up cost: ``import bearstudy``, ``bearstudy --help`` and the workflow's planning
(what ``workflow/rules/common.smk`` runs: import the planner and plan ``config.yaml``), each in a
fresh interpreter, best of N: the time inside the interpreter (from the first import on) and the
wall time of the whole process (interpreter start included), and which heavy libraries each loads.

    python benchmarks/imports.py                   # this checkout
    python benchmarks/imports.py --baseline DIR    # also a checkout at DIR (its src/ first on the path)

Targets (issue 11): import <= 0.7 s, --help <= 0.5 s, planning loads neither numba nor matplotlib.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "scipy.integrate", "scipy.optimize", "matplotlib", "zarr", "xarray", "pandas", "tqdm")

_PROBE = """
import json, sys, time
t0 = time.perf_counter()
{body}
dt = time.perf_counter() - t0
print(json.dumps({{"s": dt, "loaded": [m for m in {heavy!r} if m in sys.modules]}}))
"""

TARGETS = {
    "import bearstudy": "import bearstudy",
    "bearstudy --help": (
        "import contextlib, io\nfrom bearstudy.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n        main(['--help'])\n    except SystemExit:\n        pass"),
    "planning (common.smk)": (
        "import importlib, importlib.util, yaml\n"
        "name = 'bearstudy.plans' if importlib.util.find_spec('bearstudy.plans') else 'bearstudy.study'\n"
        "planner = importlib.import_module(name)\n"
        "planner.plan(yaml.safe_load(open({config!r})))"),
}


def probe(body: str, src: Path | None, repeat: int) -> tuple[float, float, list[str]]:
    """(best time inside the interpreter, best wall time of the whole process, modules loaded)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")])
    code = _PROBE.format(body=body, heavy=HEAVY)
    best, wall, loaded = float("inf"), float("inf"), []
    for _ in range(repeat):
        start = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                             check=True).stdout
        wall = min(wall, time.perf_counter() - start)
        res = json.loads(out.strip().splitlines()[-1])
        best, loaded = min(best, res["s"]), res["loaded"]
    return best, wall, loaded


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, help="another checkout to compare with (its src/ is used)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per target, the best is kept")
    args = ap.parse_args()
    trees = {"this": None}
    if args.baseline:
        trees = {"baseline": args.baseline / "src", "this": ROOT / "src"}
    config = str(ROOT / "config.yaml")
    rows = []
    for target, body in TARGETS.items():
        body = body.format(config=config)
        times, walls = {}, {}
        for tree, src in trees.items():
            times[tree], walls[tree], loaded = probe(body, src, args.repeat)
            rows.append((target, tree, times[tree], walls[tree], ", ".join(loaded) or "-"))
        if "baseline" in times:
            rows.append((target, "this/baseline", times["this"] / times["baseline"],
                         walls["this"] / walls["baseline"], ""))
    print(f"{'target':<24}{'tree':<15}{'import [s]':>11}{'process [s]':>13}   heavy modules loaded")
    for target, tree, t, w, loaded in rows:
        print(f"{target:<24}{tree:<15}{t:>11.3f}{w:>13.3f}   {loaded}")


if __name__ == "__main__":
    main()
