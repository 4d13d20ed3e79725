"""Ensembles: many runs of one operating point in one process (issue 23).

``simulate_ensemble`` integrates N members of one case whose start states differ by a stated,
reproducible perturbation, in threads of one process (the integrator releases the GIL:
``integrators.solve`` is ``nogil``), and returns ONE Dataset with a ``member`` dimension and the
median and 10-90 % band over members of every metric.  Nothing is shared between members but the
read-only parameter vector and the sample times: each member has its own state, stage, output and
counter arrays, so a member's bits do not depend on the number of threads (tests/test_ensemble.py).

The perturbation (docs/reproduction.md, "Ensembles"): member 0 starts from the unperturbed state
(the equilibrium start of ``simulate``); member k >= 1 starts with each roller's revolution speed
scaled by (1 + perturb xi_kj), xi_kj uniform on [-1, 1], drawn from numpy's PCG64 generator
seeded by ``SeedSequence(seed, spawn_key=(k,))``: member k's start depends on (seed, k) only, not
on the number of members or threads.  Why the revolution speeds: the Eq 5 readings whose level
the ensemble is to put an error bar on depend on them (Eq 5 as printed multiplies the revolution
speed by t), and a change of a speed leaves every contact and pocket force of the start's force
balance as it was, so the run starts in force equilibrium and no undamped contact ringing
(docs/model.md (f)) is added to the sensitivity.  The basin bound: the largest change a
perturbation makes to a slip speed, perturb x cage speed x r_o (Eq 20; r_i < r_o in Eq 14), must
stay below v_sat, the end of the linear range of the traction law (Eqs 15, 21) in which the
rolling equilibrium and its modes live (``perturb_limit``); 0.0172 at 3000 r/min.

The memory guard counts every member's samples (``check_ensemble_memory``).  Planning the
workflow's ensembles (``plan_ensemble``) imports neither Numba nor the integrators.
"""

from __future__ import annotations

import json
import math
import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from .params import SWITCHES, VARIANTS, Field, ParameterError, Params, did_you_mean
from .settings import SolverSettings, memory_limit

if TYPE_CHECKING:
    import xarray as xr

ENSEMBLE = "ensemble"
#: the state the perturbation acts on (the dataset's name of it)
PERTURBED = "orbit_speed"
#: The ensemble's own settings: unit, long name, allowed range, default (ParameterError style).
ENSEMBLE_FIELDS: dict[str, Field] = {
    "members": Field("1", "number of ensemble members", lo=1, hi=100_000, lo_open=False, integer=True,
                     default=8),
    "perturb": Field("1", "relative perturbation of the roller revolution speeds at the start",
                     lo=0.0, lo_open=False, hi=1.0, hi_open=True, default=1e-6),
    "seed": Field("1", "seed of the perturbation's random generator", lo=0, hi=2**53, lo_open=False,
                  integer=True, default=0),
    "threads": Field("1", "threads integrating the members", lo=1, hi=4096, lo_open=False,
                     integer=True, default=None),
}
#: the whole-run metrics that get a median and 10-90 % band over members
BAND_METRICS = ("ptp", "rms", "rm", "kurtosis", "roller_slip", "roller_slip_rate", "cage_slip_rate",
                "roller_displacement")
BAND = {"median": (50.0, "median over members of the"),
        "p10": (10.0, "10th percentile over members of the"),
        "p90": (90.0, "90th percentile over members of the")}


class _Cancelled(RuntimeError):
    """A member stopped because another failed or Ctrl-C was pressed."""


# ------------------------------------------------------------------ the checks
def check_value(name: str, value: Any) -> Any:
    """One ensemble setting checked against ``ENSEMBLE_FIELDS`` (ParameterError naming it)."""
    return ENSEMBLE_FIELDS[name].check(name, value)


def perturb_limit(params: Params) -> float:
    """The largest relative perturbation of the revolution speeds that keeps the start in the
    rolling equilibrium's basin: perturb x cage_pure x r_o < v_sat (Eq 20 with Eq 33; Eqs 15, 21:
    the traction is linear in the slip speed below v_sat).  inf without rotation."""
    rate = params.cage_pure * params.r_o
    return math.inf if rate <= 0.0 else params.v_sat / rate


def check_perturb(perturb: Any, params: Params) -> float:
    perturb = check_value("perturb", perturb)
    limit = perturb_limit(params)
    if perturb > 0.0 and not math.isfinite(limit):
        raise ParameterError(f"perturb = {perturb:g} is invalid at speed = {params.speed:g} r/min: a "
                             "relative perturbation of zero revolution speeds changes nothing; allowed "
                             "is perturb = 0, or speed > 0")
    if perturb >= limit:
        raise ParameterError(
            f"perturb = {perturb:g} is invalid: the start would leave the rolling equilibrium's basin; "
            f"allowed is 0 <= perturb < {limit:.4g} (perturb x cage speed {params.cage_pure:.4g} rad/s "
            f"x r_o must stay below v_sat = {params.v_sat:g} m/s, the linear range of the traction, "
            "Eqs 15, 20, 21)")
    return perturb


def resolve_threads(threads: Any, members: int) -> int:
    """The threads of a run: ``threads`` if given, else NUMBA_NUM_THREADS, else the cores this
    process may run on (os.sched_getaffinity); never more than the members."""
    if threads is None and os.environ.get("NUMBA_NUM_THREADS", "").strip():
        threads = os.environ["NUMBA_NUM_THREADS"].strip()
        if not threads.isdigit():
            raise ParameterError(f"NUMBA_NUM_THREADS = {threads!r} is invalid: allowed is an integer >= 1")
        threads = int(threads)
    if threads is None:
        try:
            threads = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            threads = os.cpu_count() or 1
    return min(check_value("threads", threads), members)


def ensemble_memory_bytes(settings: SolverSettings, Z: int, members: int) -> int:
    """The memory an ensemble needs: every member's samples, each counted as a whole run's
    (settings.bytes_per_sample: the state, accelerations, forces and the dataset's copies)."""
    return members * settings.memory_bytes(Z)


def check_ensemble_memory(settings: SolverSettings, Z: int, members: int) -> None:
    """Refuse, before any member runs, an ensemble whose members' samples do not fit the memory
    limit (settings.memory_limit), naming the members and how many fit."""
    settings.check_memory(Z)  # one member: the run's own message
    need = ensemble_memory_bytes(settings, Z, members)
    limit, source = memory_limit()
    if need <= limit:
        return
    fit = int(limit // settings.memory_bytes(Z))
    gib = 2.0**30
    raise ParameterError(
        f"members = {members} is invalid for this window: {members} members of {settings.n_samples} "
        f"samples need about {need / gib:.3g} GiB of memory, more than the limit of {limit / gib:.3g} "
        f"GiB ({source}); allowed is members <= {fit}, or a lower sample_rate or a shorter window")


# ------------------------------------------------------------------ the start states
def member_factors(members: int, perturb: float, seed: int, Z: int) -> np.ndarray:
    """(members, Z): the factor on each roller's revolution speed at the start; row 0 is ones
    (the unperturbed run), row k 1 + perturb xi, xi uniform on [-1, 1] from the generator of
    SeedSequence(seed, spawn_key=(k,)) (independent of the number of members)."""
    out = np.ones((members, Z))
    for k in range(1, members):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
        out[k] = 1.0 + perturb * rng.uniform(-1.0, 1.0, Z)
    return out


def member_starts(params: Params, settings: SolverSettings, factors: np.ndarray) -> np.ndarray:
    """(members, 2 nq): the start state of ``simulate`` with the revolution speeds scaled."""
    from . import kernels as K
    from .equilibrium import equilibrium_state, zero_state

    y = equilibrium_state(params) if settings.initial == "equilibrium" else zero_state(params)
    L = K.layout(params.Z)
    w_dot = slice(L["nq"] + L["w"].start, L["nq"] + L["w"].stop)
    starts = np.repeat(y[None, :], factors.shape[0], axis=0)
    starts[:, w_dot] = y[w_dot] * factors
    return starts


# ------------------------------------------------------------------ the run
def simulate_ensemble(params: Params | None = None, settings: SolverSettings | None = None, *,
                      members: int = 8, perturb: float = 1e-6, seed: int = 0, threads: int | None = None,
                      tolerate_divergence: bool = False,
                      report: Callable[[int, float], None] | None = None,
                      **overrides: Any) -> xr.Dataset:
    """``members`` runs of one operating point, their start states perturbed (module doc), as one
    Dataset with a ``member`` dimension and the median and 10-90 % band over members of every
    metric (``<metric>_median``, ``_p10``, ``_p90``).  Member 0 is the unperturbed run (the bits
    of ``simulate``).  ``threads``: module doc of ``resolve_threads``.  A member's solver fault
    raises SimulationError (the other members are stopped) unless ``tolerate_divergence``: then
    that member is recorded as diverged (NaN metrics, ``diverged`` = 1).  ``report(member, t)``
    is called after each simulated chunk of a member.  ``overrides``: as ``simulate``'s.

    Example: ``simulate_ensemble(members=8, perturb=1e-6, seed=1, duration=0.3)``."""
    start = time.perf_counter()
    members = check_value("members", members)
    seed = check_value("seed", seed)
    from .simulate import resolve_arguments

    params, settings = resolve_arguments(params, settings, overrides, ENSEMBLE_FIELDS)
    perturb = check_perturb(perturb, params)
    n_threads = resolve_threads(threads, members)
    check_ensemble_memory(settings, params.Z, members)
    factors = member_factors(members, perturb, seed, params.Z)
    starts = member_starts(params, settings, factors)

    from .dataset import build_dataset, diverged_dataset
    from .simulate import SimulationError, integrate

    stop = threading.Event()

    def run(k: int) -> tuple[xr.Dataset, float, float]:
        def chunk(t: float) -> None:
            if stop.is_set():
                raise _Cancelled(f"member {k} stopped")
            if report is not None:
                report(k, t)

        if stop.is_set():
            raise _Cancelled(f"member {k} stopped")
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            times, states, stats = integrate(params, settings, y0=starts[k], report=chunk)
        except SimulationError as err:
            if not tolerate_divergence:
                stop.set()
                raise
            cpu = time.thread_time() - c0
            return diverged_dataset(params, settings, err), time.perf_counter() - t0, cpu
        except BaseException:
            stop.set()
            raise
        cpu = time.thread_time() - c0  # this member's integration, CPU of its own thread
        return build_dataset(params, settings, times, states, stats), time.perf_counter() - t0, cpu

    t_int = time.perf_counter()
    with ThreadPoolExecutor(max_workers=n_threads, thread_name_prefix="bearstudy-member") as pool:
        futures = [pool.submit(run, k) for k in range(members)]
        try:
            results = [f.result() for f in futures]
        except BaseException as exc:  # the first failure (or Ctrl-C): stop the rest, raise it
            stop.set()
            for f in futures:
                f.cancel()
            errors = [f.exception() for f in futures if not f.cancelled()]
            real = [e for e in errors if e is not None and not isinstance(e, _Cancelled)]
            if real and not isinstance(exc, KeyboardInterrupt):
                raise real[0] from None
            raise
    wall_integrate = time.perf_counter() - t_int
    ds = assemble([r[0] for r in results], factors, perturb, seed)
    ds.attrs.update({
        "ensemble_threads": n_threads,
        "wall_time_integrate": wall_integrate,  # the integration phase of the whole ensemble
        "wall_time_members": json.dumps([round(r[1], 6) for r in results]),
        "cpu_time_integrate_members": json.dumps([round(r[2], 6) for r in results]),
        "ensemble_perturb_limit": perturb_limit(params),
    })
    ds.attrs["wall_time"] = time.perf_counter() - start
    return ds


_MEMBER_STATS = ("n_accepted", "n_rejected", "n_rhs")


def assemble(runs: Sequence[xr.Dataset], factors: np.ndarray, perturb: float, seed: int) -> xr.Dataset:
    """The members' Datasets (``build_dataset`` or ``diverged_dataset``) as one, with the
    perturbation, the per-member counters, a divergence flag and the bands over members."""
    import warnings

    import xarray as xr

    members = len(runs)
    parts = []
    failures = {}
    for k, run in enumerate(runs):
        status = run.attrs.get("status", "ok")
        if status != "ok":
            failures[str(k)] = run.attrs.get("failure", "")
        extra = {name: xr.Variable((), np.int64(run.attrs.get(name, -1)), {
            "units": "1", "long_name": {"n_accepted": "accepted steps", "n_rejected": "rejected steps",
                                        "n_rhs": "right-hand side calls"}[name] + " (-1: diverged)"})
            for name in _MEMBER_STATS}
        extra["diverged"] = xr.Variable((), np.int8(status != "ok"), {
            "long_name": "the member has no result past its solver fault",
            "flag_values": np.array([0, 1], np.int8), "flag_meanings": "ok diverged"})
        run = run.assign(extra)  # one update per member (each of xarray's costs a merge)
        run.attrs = {k2: v for k2, v in run.attrs.items()
                     if k2 not in (*_MEMBER_STATS, "wall_time_integrate", "status", "failure",
                                   "failure_time", "failure_step", "failure_components",
                                   "samples_before_failure", "collapse_step")}
        parts.append(run)
    ds = xr.concat(parts, dim="member", data_vars="all", coords="minimal", compat="override",
                   join="exact", combine_attrs="drop_conflicts")
    ds = ds.assign_coords(member=("member", np.arange(members), {
        "units": "1", "long_name": "ensemble member (0: the unperturbed start)"}))
    new = {"perturbation": xr.Variable(("member", "roller"), factors - 1.0, {
        "units": "1", "long_name": "relative change of each roller's revolution speed at the start"})}
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # every member diverged: NaN
        for name in BAND_METRICS:
            da = ds[name]
            for suffix, (q, text) in BAND.items():
                axis = da.dims.index("member")
                values = np.nanpercentile(da.values, q, axis=axis)
                new[f"{name}_{suffix}"] = xr.Variable(
                    tuple(d for d in da.dims if d != "member"), values,
                    {"units": da.attrs["units"], "long_name": f"{text} {da.attrs['long_name']}"})
    attrs = dict(ds.attrs)
    ds = ds.assign(new)  # one update
    ds.attrs = attrs
    ds.attrs.update({
        "ensemble_members": members, "ensemble_perturb": perturb, "ensemble_seed": seed,
        "ensemble_perturbed_state": f"{PERTURBED} (the roller revolution speeds dw_j/dt)",
        "ensemble_perturbation": "member 0 unperturbed; member k: each roller's revolution speed x "
                                 "(1 + perturb xi), xi uniform on [-1, 1] from numpy PCG64 seeded by "
                                 "SeedSequence(seed, spawn_key=(k,))",
        "status": "ok" if not failures else ("diverged" if len(failures) == members else "partly diverged"),
        "failures": json.dumps(failures),
        "title": f"{ds.attrs.get('title', 'bearstudy run')}: ensemble of {members} (perturb {perturb:g}, "
                 f"seed {seed})",
    })
    return ds


def ensemble_text(ds: xr.Dataset) -> str:
    """The headline of an ensemble: per signal, the median and 10-90 % band of PTP and RMS (of
    the workflow's aggregate: per case, over its windows)."""
    a = ds.attrs
    if "case" in ds.dims:  # results/ensemble.zarr
        lines = [a.get("title", "bearstudy ensembles"),
                 f"members {a.get('ensemble_members')}, perturbation {a.get('ensemble_perturb')}, seed "
                 f"{a.get('ensemble_seed')}, windows of {a.get('window_length')} s; per case and signal "
                 "the median over windows of the windowed PTP's median and 10-90 % band over members",
                 f"{'case':<32}{'signal':<8}{'PTP median':>12}{'p10':>12}{'p90':>12}   [m s-2]"]
        for c in ds["case"].values:
            for s in ds["signal"].values:
                v = [float(ds[f"ptp_{q}"].sel(case=c, signal=s).median("window")) for q in BAND]
                lines.append(f"{str(c):<32}{str(s):<8}{v[0]:>12.4g}{v[1]:>12.4g}{v[2]:>12.4g}")
        return "\n".join(lines)
    lines = [a.get("title", "bearstudy ensemble"),
             f"members {a.get('ensemble_members')}, perturbation {a.get('ensemble_perturb')} on "
             f"{a.get('ensemble_perturbed_state', PERTURBED)}, seed {a.get('ensemble_seed')}, "
             f"status {a.get('status', 'ok')}",
             f"{'signal':<8}{'PTP median':>12}{'PTP 10-90 %':>24}{'RMS median':>12}{'RMS 10-90 %':>24}"
             "   [m s-2]"]
    for s in ds["signal"].values:
        v = {f"{m}_{q}": float(ds[f"{m}_{q}"].sel(signal=s)) for m in ("ptp", "rms") for q in BAND}
        lines.append(f"{s:<8}{v['ptp_median']:>12.4g}{v['ptp_p10']:>12.4g}{v['ptp_p90']:>12.4g}"
                     f"{v['rms_median']:>12.4g}{v['rms_p10']:>12.4g}{v['rms_p90']:>12.4g}")
    for m, label in (("roller_slip_rate", "roller slip rate (Eq 30)"), ("cage_slip_rate",
                                                                        "cage slip rate (Eq 32)")):
        lines.append(f"{label}: median {float(ds[f'{m}_median']):.4g} %, 10-90 % "
                     f"[{float(ds[f'{m}_p10']):.4g}, {float(ds[f'{m}_p90']):.4g}] %")
    return "\n".join(lines)


# ------------------------------------------------------------------ command line
def add_cli_options(parser: Any) -> None:
    """``bearstudy simulate --ensemble N --perturb SIZE [--seed S] [--threads T]``."""
    group = parser.add_argument_group("ensemble (bearstudy.simulate_ensemble; docs/reproduction.md)")
    group.add_argument("--ensemble", dest="ensemble", default=None, metavar="N",
                       help="run N members of this operating point in one process, their roller "
                            "revolution speeds perturbed at the start (member 0 unperturbed); one "
                            "store with a member dimension")
    group.add_argument("--perturb", dest="perturb", default=None, metavar="SIZE",
                       help="relative perturbation of the revolution speeds (0 <= SIZE < v_sat / "
                            "(cage speed r_o), 0.0172 at 3000 r/min); required with --ensemble")
    group.add_argument("--seed", dest="seed", default=None, metavar="S",
                       help="seed of the perturbation, an integer >= 0 (default 0)")
    group.add_argument("--threads", dest="threads", default=None, metavar="T",
                       help="threads (default: NUMBA_NUM_THREADS, else the cores this process may use)")


def cli_options(args: Any) -> dict[str, Any] | None:
    """The ensemble options of a parsed ``simulate`` command line, checked (None without
    --ensemble); the options without --ensemble are refused."""
    given = {k: getattr(args, k, None) for k in ("ensemble", "perturb", "seed", "threads")}
    if given["ensemble"] is None:
        extra = [k for k, v in given.items() if v is not None]
        if extra:
            raise ParameterError(f"--{extra[0]} {given[extra[0]]} is invalid without --ensemble N: "
                                 "allowed only with an ensemble")
        return None
    if given["perturb"] is None:
        raise ParameterError("--perturb is missing: --ensemble N needs --perturb SIZE (0 <= SIZE, "
                             "the relative perturbation of the revolution speeds)")
    out = {"members": ENSEMBLE_FIELDS["members"].parse("ensemble", given["ensemble"]),
           "perturb": ENSEMBLE_FIELDS["perturb"].parse("perturb", given["perturb"]),
           "seed": ENSEMBLE_FIELDS["seed"].parse("seed", given["seed"] or "0")}
    if given["threads"] is not None:
        out["threads"] = ENSEMBLE_FIELDS["threads"].parse("threads", given["threads"])
    return out


# ------------------------------------------------------------------ the workflow's ensembles
_KEYS = ("description", "members", "perturb", "seed", "base", "solver", "window", "settings", "cases",
         "claim", "under")
_UNDER_KEYS = ("members", "setting", "grids", "cases")
#: the store of the ensembles of Tables 2-3 and the gravity grid under every case (issue 20)
ENSEMBLE_UNDER = "ensemble_under"
_CASE_KEYS = ("name", "ablation", "set", "solver", "description")


class _EnsembleBlock:
    """A workflow config's ``ensemble`` block, checked: the ensemble's settings, the model and
    solver every case starts from, the named solver settings and the (unchecked) cases."""

    def __init__(self, members: int, perturb: float, seed: int, window: Any, common: dict[str, Any],
                 solver: dict[str, Any], named: dict[str, Any], cases: list[Any],
                 claim: tuple[float, float] = (1.2, 2.5), under: Any = None):
        self.members, self.perturb, self.seed, self.window = members, perturb, seed, window
        self.common, self.solver, self.named, self.cases = common, solver, named, cases
        self.claim, self.under = claim, under


def _ensemble_block(config: Mapping[str, Any]) -> _EnsembleBlock | None:
    """The config checks of :func:`plan_ensemble`: the block's keys, ``members``, ``perturb``,
    ``seed``, ``window``, ``base`` over the config's params, ``solver`` over the config's solver,
    ``settings`` and the list of ``cases`` (None without the block)."""
    from .plans import ConfigError, _check_mapping

    cfg = config.get(ENSEMBLE)
    if cfg is None:
        return None
    cfg = _check_mapping(ENSEMBLE, cfg)
    for key in cfg:
        if key not in _KEYS:
            raise ConfigError(f"ensemble.{key} is unknown: allowed are {', '.join(_KEYS)}")

    def value(name: str) -> Any:
        try:
            return check_value(name, cfg.get(name, ENSEMBLE_FIELDS[name].default))
        except ParameterError as err:
            raise ConfigError(f"ensemble.{err}") from None

    members, perturb, seed = value("members"), value("perturb"), value("seed")
    window = cfg.get("window", 0.1)
    if isinstance(window, bool) or not isinstance(window, (int, float)) or not 0 < window < 1e4:
        raise ConfigError(f"ensemble.window = {window!r} is invalid: allowed is a number of seconds > 0")
    common = {**_check_mapping("params", config.get("params")),
              **_check_mapping("ensemble.base", cfg.get("base"))}
    solver = {**_check_mapping("solver", config.get("solver")),
              **_check_mapping("ensemble.solver", cfg.get("solver"))}
    named = _check_mapping("ensemble.settings", cfg.get("settings")) or {"": {}}
    cases = cfg.get("cases")
    if not isinstance(cases, list) or not cases:
        raise ConfigError(f"ensemble.cases = {cases!r} is invalid: allowed is a non-empty list of "
                          "{name, ablation, set, solver, description}")
    claim = cfg.get("claim", [1.2, 2.5])
    if (not isinstance(claim, (list, tuple)) or len(claim) != 2
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in claim)
            or not 0 <= claim[0] < claim[1] < 1e4):
        raise ConfigError(f"ensemble.claim = {claim!r} is invalid: allowed is [start, end] in seconds, "
                          "0 <= start < end (the span the levels are taken over, bearstudy.fit)")
    return _EnsembleBlock(members, perturb, seed, window, common, solver, named, cases,
                          (float(claim[0]), float(claim[1])), cfg.get("under"))


def _case_model(path: str, item: Any, common: Mapping[str, Any],
                known: Mapping[str, Any]) -> tuple[dict[str, Any], str, Any, dict[str, Any], Params]:
    """The case expansion of :func:`plan_ensemble`: one entry of ``cases`` (at key ``path``)
    checked, and its model: the common values, its ablation case's switches, then its ``set``.
    Returns the entry, its name, its ablation reading (or None), the values and their Params."""
    from .plans import NAME_LIMIT, ConfigError, _check_mapping, _check_params

    item = _check_mapping(path, item)
    for key in item:
        if key not in _CASE_KEYS:
            raise ConfigError(f"{path}.{key} is unknown: allowed are {', '.join(_CASE_KEYS)}")
    name = item.get("name")
    if not isinstance(name, str) or not name.replace("_", "a").isalnum() or not name.isascii() \
            or len(name) > NAME_LIMIT or "__" in name:
        raise ConfigError(f"{path}.name = {name!r} is invalid: allowed is a word of ASCII letters, "
                          f"digits and single _, at most {NAME_LIMIT} characters (it names files)")
    values = {"variant": "consistent", **common}
    reading = item.get("ablation")
    if reading is not None:
        if reading not in known:
            hint = did_you_mean(str(reading), known)
            raise ConfigError(f"{path}.ablation = {reading!r} is invalid: allowed is an ablation case "
                              f"name (bearstudy.ablation.ablation_cases){hint}")
        values.update(known[reading]["switches"])
    own = _check_mapping(f"{path}.set", item.get("set"))
    if reading is not None and "variant" in own:
        raise ConfigError(f"{path}.set.variant is invalid with {path}.ablation: the ablation case "
                          "sets the switches")
    values.update(own)
    return item, name, reading, values, _check_params(f"{path}.set", values)


def _cross_settings(study: Any, block: _EnsembleBlock, path: str, item: Mapping[str, Any], name: str,
                    reading: Any, values: dict[str, Any], params: Params) -> None:
    """The settings crossing of :func:`plan_ensemble`: one case of ``cases`` (at key ``path``)
    added to ``study`` once for every named solver setting (CASE__SETTING), each checked against
    the perturbation's basin bound, the memory guard and the window."""
    from .plans import OWN_VARIANTS, Case, ConfigError, _check_mapping, _check_solver

    window = block.window
    for setting, extra in block.named.items():
        label = f"{name}__{setting}" if setting else name
        if label in study.cases:
            raise ConfigError(f"{path}.name = {name!r} is invalid: the names must be unique")
        run = {**block.solver, **_check_mapping(f"ensemble.settings.{setting}", extra),
               **_check_mapping(f"{path}.solver", item.get("solver"))}
        settings = _check_solver(f"{path}.solver" if not setting else f"ensemble.settings.{setting}",
                                 run)
        try:
            check_perturb(block.perturb, params)
            check_ensemble_memory(settings, params.Z, block.members)
        except ParameterError as err:
            raise ConfigError(f"ensemble ({label}): {err}") from None
        n = window * settings.sample_rate
        if abs(n - round(n)) > 1e-9 * n or round(n) < 4 or settings.duration - settings.settle < window:
            raise ConfigError(f"ensemble.window = {window:g} s is invalid for {label}: allowed is a "
                              f"whole number (>= 4) of samples at {settings.sample_rate:g} Hz within "
                              f"the sampled time {settings.duration - settings.settle:g} s")
        coords = {"case": label, "base": name, "readings": printed_readings(params),
                  "setting_name": setting or "default"}
        description = str(item.get("description", "")) or (
            f"ablation case {reading}" if reading else "the configured model")
        study.cases[label] = Case(ENSEMBLE, label, coords, values, run,
                                  tolerate_divergence=params.variant not in OWN_VARIANTS,
                                  description=description)


def plan_ensemble(config: Mapping[str, Any]) -> Any:
    """The ensembles of a workflow config's ``ensemble`` block (None without it, or null): a
    ``plans.Study`` named 'ensemble' whose cases are the block's ``cases`` (each crossed with
    every named solver setting of ``settings``, named CASE__SETTING), with ``members``,
    ``perturb``, ``seed`` and ``window`` as attributes of the returned plan.  A case's model:
    the config's params, the block's ``base``, the switches of the ablation case named by its
    ``ablation`` key (bearstudy.plans_ablation.ablation_cases: only_beta, pair_beta_inertia, ...), then
    its ``set``.  Every value checked with its key path (plans.ConfigError), the perturbation
    against each case's basin bound and the memory guard against every member's samples."""
    from .plans import Study
    from .plans_ablation import ablation_cases

    block = _ensemble_block(config)
    if block is None:
        return None
    known = ablation_cases()
    study = Study(ENSEMBLE, ("case",))
    for i, item in enumerate(block.cases):
        path = f"ensemble.cases[{i}]"
        item, name, reading, values, params = _case_model(path, item, block.common, known)
        _cross_settings(study, block, path, item, name, reading, values, params)
    return EnsemblePlan(study, block.members, block.perturb, block.seed, float(block.window), block.claim)


def plan_ensemble_under(config: Mapping[str, Any]) -> Any:
    """Issue 20: Tables 2-3 (m_out, m_in) and Sect 4.1 (gravity) under EVERY case of the
    ``ensemble`` block, as ensembles (``ensemble.under``: ``members``, default 4; ``setting``, one
    name of ``settings``, default the first; ``grids``, any of m_out, m_in, gravity; ``cases``,
    the names of the cases to run under, default every one).  One case
    per (ensemble case, grid point), named CASE__POINT (e.g. only_beta__m_out5): the case's
    model with that one value changed, at that setting.  None without the sub-block."""
    from .plans import ConfigError, Study, _check_grid, _check_mapping, _check_params, point_label
    from .plans_ablation import UNDER_FIELDS, ablation_cases

    block = _ensemble_block(config)
    if block is None or block.under is None:
        return None
    cfg = _check_mapping("ensemble.under", block.under)
    for key in cfg:
        if key not in _UNDER_KEYS:
            raise ConfigError(f"ensemble.under.{key} is unknown: allowed are {', '.join(_UNDER_KEYS)}")
    try:
        members = check_value("members", cfg.get("members", 4))
    except ParameterError as err:
        raise ConfigError(f"ensemble.under.{err}") from None
    setting = cfg.get("setting")
    setting = next(iter(block.named)) if setting is None else setting
    if setting not in block.named:
        raise ConfigError(f"ensemble.under.setting = {setting!r} is invalid: allowed is a name of "
                          f"ensemble.settings ({', '.join(map(str, block.named)) or 'none'})")
    # a null grid is not run (a config that extends another, as .test/ does config.yaml, drops one so)
    grids = {k: v for k, v in _check_mapping("ensemble.under.grids", cfg.get("grids")).items()
             if v is not None}
    if not grids:
        raise ConfigError("ensemble.under.grids is missing: allowed are lists of " + ", ".join(UNDER_FIELDS))
    for key in grids:
        if key not in UNDER_FIELDS:
            raise ConfigError(f"ensemble.under.grids.{key} is invalid: allowed are {', '.join(UNDER_FIELDS)}")
    grids = _check_grid("ensemble.under.grids", grids, tuple(grids))
    names = [c.get("name") if isinstance(c, Mapping) else None for c in block.cases]
    only = cfg.get("cases", names)
    if not isinstance(only, list) or not only or any(n not in names for n in only):
        raise ConfigError(f"ensemble.under.cases = {only!r} is invalid: allowed is a non-empty list of "
                          f"names of ensemble.cases ({', '.join(map(str, names))})")
    one = _EnsembleBlock(members, block.perturb, block.seed, block.window, block.common, block.solver,
                         {setting: block.named[setting]}, block.cases, block.claim)
    known = ablation_cases()
    study = Study(ENSEMBLE_UNDER, ("case",))
    for i, item in enumerate(block.cases):
        path = f"ensemble.cases[{i}]"
        item, name, reading, values, _ = _case_model(path, item, block.common, known)
        if name not in only:
            continue
        for key in (k for k in UNDER_FIELDS if k in grids):  # a fixed order (a config's key order
            for v in grids[key]:                               # must not change the plan)
                point = f"{key}{point_label(key, v)}"
                changed = {**values, key: v}
                one_case = Study(ENSEMBLE_UNDER, ("case",))
                _cross_settings(one_case, one, path, item, point, reading, changed,
                                _check_params(f"ensemble.under.grids.{key}", changed))
                case = next(iter(one_case.cases.values()))
                label = f"{name}__{point}"
                if label in study.cases:
                    raise ConfigError(f"{path}.name = {name!r} is invalid: the names must be unique")
                coords = {**case.coords, "case": label, "base": name, "field": key, "value": float(v)}
                study.cases[label] = type(case)(ENSEMBLE_UNDER, label, coords, case.params, case.solver,
                                                case.tolerate_divergence,
                                                f"{case.description}; {key} = {v:g}")
    return EnsemblePlan(study, members, block.perturb, block.seed, float(block.window), block.claim)


def printed_readings(params: Params) -> str:
    """The paper's printed readings a model has on ('beta+roller_inertia'; 'none')."""
    on = [s for s in SWITCHES if VARIANTS["paper"][s] != VARIANTS["consistent"][s]
          and getattr(params, s) == VARIANTS["paper"][s]]
    return "+".join(on) or "none"


class EnsemblePlan:
    """The workflow's ensembles: the cases, and the settings every one of them runs with."""

    def __init__(self, study: Any, members: int, perturb: float, seed: int, window: float,
                 claim: tuple[float, float] = (1.2, 2.5)):
        self.study, self.members, self.perturb, self.seed, self.window = (
            study, members, perturb, seed, window)
        self.claim = claim

    @property
    def cases(self) -> dict[str, Any]:
        return self.study.cases

    def spec(self, case: str) -> dict[str, Any]:
        """What a job gets (a rule's params): the case and the ensemble's settings."""
        return {"case": self.cases[case].to_spec(), "members": self.members, "perturb": self.perturb,
                "seed": self.seed}


def windowed_members(ds: xr.Dataset, window: float, signals: Sequence[str]) -> xr.Dataset:
    """``ablation.windowed`` of every member of an ensemble store: dims (member, signal, window)."""
    import xarray as xr

    from .ablation import windowed

    keep = [*signals, "spin_speed", "cage_speed", "pocket_angle"]
    parts = []
    for k in range(ds.sizes["member"]):
        run = ds[keep].isel(member=k, drop=True).load()
        run.attrs = ds.attrs
        parts.append(windowed(run, window, signals)[["ptp", "rms"]])
    return xr.concat(parts, dim="member").assign_coords(member=ds.member)


def aggregate_ensembles(study: Any, paths: Mapping[str, str], window: float,
                        signals: Sequence[str] | None = None,
                        claim: Sequence[float] | None = None) -> xr.Dataset:
    """Every case's ensemble -> one Dataset: per window, the PTP and RMS of the pedestal signals
    (``signals``, default ablation.SIGNALS; the studies under a reading add the inner ring's) of
    each member (the ablation's windowed metrics) and their median and 10-90 % band over
    members; dims (case, member, signal, window); cases of different lengths NaN-padded.
    ``claim``: the span the levels are taken over (bearstudy.fit), kept as attribute."""
    import warnings

    import xarray as xr

    from .ablation import SIGNALS
    from .io import open_result

    signals = tuple(signals or SIGNALS)

    parts = []
    for name, case in study.cases.items():
        ds = open_result(paths[name], load=False)
        w = windowed_members(ds, window, signals)
        w["diverged"] = ds["diverged"].load()
        w["wall_time"] = xr.Variable((), float(ds.attrs.get("wall_time", np.nan)), {
            "units": "s", "long_name": "wall time of the ensemble (this machine)"})
        w = w.expand_dims(case=[name]).assign_coords(
            {k: ("case", [v]) for k, v in case.coords.items() if k != "case"})
        w = w.assign_coords(description=("case", [case.description]),
                            setting=("case", [json.dumps(case.solver, sort_keys=True)]))
        parts.append(w)
    attrs = {name: dict(var.attrs) for name, var in parts[0].variables.items()}
    out = xr.concat(parts, dim="case", join="outer", combine_attrs="drop")
    for name, var in out.variables.items():
        var.attrs = attrs.get(name, var.attrs)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # a window no member has: NaN
        for m in ("ptp", "rms"):
            da = out[m].transpose("case", "member", "signal", "window")
            for suffix, (q, text) in BAND.items():
                out[f"{m}_{suffix}"] = (("case", "signal", "window"), np.nanpercentile(da.values, q, axis=1),
                                        {"units": "m s-2", "long_name": f"{text} {da.attrs['long_name']}"})
    out["case"].attrs["long_name"] = "ensemble case"
    names = {"base": "the case of the ensemble block (without its setting or grid point)",
             "readings": "the paper's printed readings the case has on",
             "setting_name": "the named solver setting", "description": "what the case is",
             "setting": "the solver settings (JSON)",
             "field": "the grid field changed at this point (m_out, m_in, gravity)",
             "value": "the grid value (m_out, m_in: kg; gravity: g)"}
    for name, text in names.items():
        if name in out.coords:
            out[name].attrs["long_name"] = text
    first = open_result(paths[next(iter(study.cases))], load=False).attrs
    out.attrs = {"title": "bearstudy ensembles: windowed PTP and RMS of the pedestal signals, median "
                          "and 10-90 % band over members", "study": study.name, "Conventions": "CF-1.10",
                 "bearstudy_version": first.get("bearstudy_version", ""),
                 "window_length": window, "claim_span": json.dumps(list(claim or (1.2, 2.5))),
                 **{k: first[k] for k in first if k.startswith("ensemble_")
                                             and k != "ensemble_threads"},
                 "case_params": json.dumps({n: c.params for n, c in study.cases.items()}, default=str)}
    return out
