"""The RHS of several source trees, timed interleaved in one process: what each lever gave.

Each tree (a git revision of this repository, or a directory holding ``src/bearstudy``) is loaded
as its own package (its kernel modules copied into a temporary directory under a new name), so
that every kernel is compiled in this one process and the ratios against ``old`` (the kernel
before issue 23, ``benchmarks/rhs_baseline``) come from one command, on the same states, with the
same load.  Numba's cache is off (one cache directory cannot hold two trees' ``kernels.rhs``), so
each tree compiles afresh: about a minute per tree.

    python benchmarks/rhs_levers.py --tree before=58cf845 --tree now=HEAD [--tree L1=/path/to/tree]

For each variant (``consistent``, ``paper``, ``engineering``): ns per call (thread CPU time, best
of ``--repeat`` rounds, the trees interleaved in each round) and the ratio to ``old``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ["NUMBA_DISABLE_CACHE"] = "1"  # before numba is imported (see the module's text)

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks.rhs import CASES, time_per_call  # noqa: E402
from benchmarks.rhs_baseline import kernels as OLD  # noqa: E402

from bearstudy import Params, SolverSettings  # noqa: E402
from bearstudy.simulate import integrate  # noqa: E402

#: the modules that kernels.rhs is built from (each imports only these, relatively)
MODULES = ("jitcache", "elementary", "laws", "kernels", "interface", "integrators")


def load_tree(name: str, where: str, into: Path):
    """``kernels`` of the tree ``where`` (a git revision or a directory), as package ``name``."""
    pkg = into / name
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for m in MODULES:
        if Path(where).is_dir():
            text = (Path(where) / "src" / "bearstudy" / f"{m}.py").read_text()
        else:
            text = subprocess.run(["git", "-C", str(ROOT), "show", f"{where}:src/bearstudy/{m}.py"],
                                  check=True, capture_output=True, text=True).stdout
        (pkg / f"{m}.py").write_text(text)
    return importlib.import_module(f"{name}.kernels")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", action="append", required=True, metavar="NAME=REV_OR_DIR")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--calls", type=int, default=30_000)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="rhs_levers_"))
    sys.path.insert(0, str(tmp))
    trees = {"old": OLD}
    for spec in args.tree:
        name, where = spec.split("=", 1)
        trees[name] = load_tree(f"tree_{name.replace('-', '_')}", where, tmp)
    print(f"RHS per call [ns] over the states of a 20 ms run, trees interleaved in one process, best "
          f"of {args.repeat} x {args.calls} calls, thread CPU time; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'variant':<13}" + "".join(f"{n:>10}" for n in trees) + "".join(f"{n + '/old':>12}" for n in trees
                                                                          if n != "old"))
    for label, over in CASES[:3]:
        params = Params.from_dict(over)
        p = params.to_array()
        _, states, _ = integrate(params, SolverSettings(duration=0.02, settle=0.0))
        states = np.ascontiguousarray(states)
        out = np.empty(states.shape[1])
        best = dict.fromkeys(trees, np.inf)
        for _ in range(args.repeat):
            for name, k in trees.items():
                best[name] = min(best[name], time_per_call(k.rhs, p, states, out, args.calls))
        print(f"{label:<13}" + "".join(f"{best[n] * 1e9:>10.0f}" for n in trees)
              + "".join(f"{best[n] / best['old']:>12.3f}" for n in trees if n != "old"), flush=True)


if __name__ == "__main__":
    main()
