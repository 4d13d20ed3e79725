"""One operating point: integrate, sample at a fixed rate, compute metrics, return a Dataset."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
import xarray as xr

from . import __version__
from . import integrators as I
from . import kernels as K
from . import metrics as M
from .equilibrium import equilibrium_state, zero_state
from .params import FIELDS, VARIANTS, Field, ParameterError, Params, did_you_mean


class SimulationError(RuntimeError):
    """The integration failed: it says when (t), with which step (h) and on which components."""

    def __init__(self, message: str, t: float, h: float, components: list[str]):
        super().__init__(message)
        self.t, self.h, self.components = t, h, components
        #: (sample times, sampled states) written before the fault, when the runner has them
        self.partial: tuple[np.ndarray, np.ndarray] | None = None


#: Absolute tolerance per state group (SI), and whether rtol applies to the group.  Angles are
#: phases that grow without bound, so only an absolute error means anything for them.
ATOL_GROUPS: dict[str, tuple[float, bool, str]] = {
    "spin_angle": (1e-6, False, "rad"),
    "angle": (1e-10, False, "rad"),  # revolution and cage angles: pocket force k_c r_m = 1.9e6 N/rad
    "displacement": (1e-13, True, "m"),  # contact stiffness ~1e9 N/m: 1e-4 N
    "spin_speed": (1e-4, True, "rad s-1"),
    "angular_speed": (1e-4, True, "rad s-1"),
    "velocity": (1e-7, True, "m s-1"),
}

SOLVER_FIELDS: dict[str, Field] = {
    "duration": Field("s", "simulated time", lo=0.0, hi=1e4),
    "settle": Field("s", "settling time discarded before sampling", lo=0.0, lo_open=False),
    "sample_rate": Field("Hz", "output sample rate", lo=0.0, hi=1e7),
    "method": Field("", "integrator", choices=I.METHODS),
    "rtol": Field("1", "relative tolerance", lo=1e-14, hi=1.0, lo_open=False, hi_open=True),
    "atol_scale": Field("1", "factor on every absolute tolerance", lo=0.0, hi=1e6),
    "h": Field("s", "RK4 step size", lo=0.0, hi=1.0),
    "max_step": Field("s", "largest step of the adaptive methods", lo=0.0),
    "max_steps": Field("1", "step budget", lo=0, integer=True),
    "initial": Field("", "initial state", choices=("equilibrium", "zero")),
}

MAX_SAMPLES = 20_000_000  # memory guard on the sampled state (88 doubles each)


@dataclass(frozen=True)
class SolverSettings:
    """Integration and sampling settings (defaults chosen by convergence: docs/model.md)."""

    duration: float = 1.0
    settle: float = 0.2
    sample_rate: float = 20000.0
    method: str = "dop853"
    rtol: float = 1e-7
    atol_scale: float = 1.0
    h: float = 2e-7
    max_step: float = 1e-4
    max_steps: int = 200_000_000
    initial: str = "equilibrium"
    atol: dict[str, float] = field(default_factory=lambda: {k: v[0] for k, v in ATOL_GROUPS.items()})

    def __post_init__(self) -> None:
        for name, spec in SOLVER_FIELDS.items():
            object.__setattr__(self, name, spec.check(name, getattr(self, name)))
        unknown = set(self.atol) - set(ATOL_GROUPS)
        if unknown:
            raise ParameterError(f"atol group {sorted(unknown)[0]!r} is unknown: allowed are "
                                 + ", ".join(ATOL_GROUPS))
        atol = {k: v[0] for k, v in ATOL_GROUPS.items()}
        atol.update({k: Field("", "", lo=0.0).check(f"atol[{k}]", v) for k, v in self.atol.items()})
        object.__setattr__(self, "atol", atol)
        if self.settle >= self.duration:
            raise ParameterError(f"settle = {self.settle:g} s is invalid: allowed is 0 <= settle < "
                                 f"duration = {self.duration:g} s")
        n = self.n_samples
        if n < 2:
            raise ParameterError(
                f"sample_rate = {self.sample_rate:g} Hz is invalid: the sampled window "
                f"(duration - settle = {self.duration - self.settle:g} s) must hold at least 2 "
                f"samples, so allowed is sample_rate >= {2 / (self.duration - self.settle):g} Hz")
        if n > MAX_SAMPLES:
            raise ParameterError(
                f"sample_rate = {self.sample_rate:g} Hz is invalid: {n} samples exceed the limit "
                f"of {MAX_SAMPLES}; allowed is sample_rate <= "
                f"{MAX_SAMPLES / (self.duration - self.settle):g} Hz for this window")

    @property
    def n_samples(self) -> int:
        return int(math.floor((self.duration - self.settle) * self.sample_rate * (1 + 1e-12)))

    def sample_times(self) -> np.ndarray:
        return self.settle + np.arange(self.n_samples) / self.sample_rate

    def tolerances(self, Z: int) -> tuple[np.ndarray, np.ndarray]:
        """Per-component atol and rtol vectors for the error norm."""
        groups = (["spin_angle"] * Z + ["angle"] * Z + ["displacement"] * Z
                  + ["displacement", "displacement", "angle", "displacement", "displacement"])
        vel = {"spin_angle": "spin_speed", "angle": "angular_speed", "displacement": "velocity"}
        groups = groups + [vel[g] for g in groups]
        atol = np.array([self.atol[g] for g in groups]) * self.atol_scale
        rtol = np.array([self.rtol if ATOL_GROUPS[g][1] else 0.0 for g in groups])
        return atol, rtol

    def tighter(self, factor: float) -> SolverSettings:
        """The same settings with rtol and every atol divided by ``factor``."""
        return replace(self, rtol=self.rtol / factor, atol_scale=self.atol_scale / factor,
                       h=self.h / factor ** 0.25)


def _fail(status: int, info: np.ndarray, Z: int, y: np.ndarray) -> SimulationError:
    names = K.state_names(Z)
    comps = []
    bad = int(info[2])
    if 0 <= bad < len(names):
        comps.append(names[bad])
    comps += [names[i] for i in np.flatnonzero(~np.isfinite(y)) if names[i] not in comps][:5]
    what = ", ".join(comps) if comps else "no single component"
    return SimulationError(
        f"integration failed at t = {info[0]:.9g} s with step h = {info[1]:.3g} s: "
        f"{I.STATUS_TEXT[status]} (offending components: {what})", float(info[0]), float(info[1]),
        comps)


def integrate(params: Params, settings: SolverSettings, y0: np.ndarray | None = None,
              progress: bool = False) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Integrate from t = 0 to ``settings.duration``.  Returns (sample times, sampled states,
    counters).  Raises SimulationError on a solver fault: never a truncated result."""
    p = params.to_array()
    if y0 is None:
        y0 = equilibrium_state(params) if settings.initial == "equilibrium" else zero_state(params)
    y = np.array(y0, dtype=float)
    f = np.empty_like(y)
    K.rhs(0.0, y, p, f)
    tb = I.TABLEAUX[settings.method]
    method = I.METHODS.index(settings.method)
    atol, rtol = settings.tolerances(params.Z)
    times = settings.sample_times()
    out = np.empty((times.size, y.size))
    counters = np.zeros(3, dtype=np.int64)
    counters[2] = 1
    info = np.zeros(3)
    if method == I.RK4:
        h = settings.h
    else:
        h = I.first_step(K.rhs, p, 0.0, y, f, tb.order, atol, rtol, settings.duration,
                         settings.max_step)
        counters[2] += 1
    n_chunks = max(1, min(200, int(settings.duration / 1e-3)))
    edges = np.linspace(0.0, settings.duration, n_chunks + 1)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=settings.duration, unit="sim s", unit_scale=False, desc="simulate",
                   bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]")
    t, i_sample = 0.0, 0
    start = time.perf_counter()
    try:
        for t_end in edges[1:]:
            status, t, h, i_sample = I.solve(
                K.rhs, p, method, t, float(t_end), y, f, h, tb.A, tb.B, tb.C, tb.E, tb.E3, tb.P,
                tb.n_stages, tb.error_order, atol, rtol, settings.max_step, settings.max_steps,
                counters, info, times, i_sample, out)
            if status != I.STATUS_OK:
                err = _fail(status, info, params.Z, y)
                err.partial = (times[:i_sample].copy(), out[:i_sample].copy())
                raise err
            if bar is not None:
                bar.update(float(t_end) - bar.n)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    if i_sample != times.size:  # cannot happen unless the sampling logic is broken
        raise SimulationError(f"only {i_sample} of {times.size} samples were written", t, h, [])
    stats = {"n_accepted": int(counters[0]), "n_rejected": int(counters[1]),
             "n_rhs": int(counters[2]), "wall_time_integrate": wall}
    return times, out, stats


def _var(data, dims, units, long_name, **attrs) -> xr.Variable:
    return xr.Variable(dims, data, attrs={"units": units, "long_name": long_name, **attrs})


def simulate(params: Params | None = None, settings: SolverSettings | None = None, *,
             progress: bool = False, **overrides: Any) -> xr.Dataset:
    """Simulate one operating point and return a self-describing Dataset.

    ``overrides`` are parameter or solver-setting names, e.g.
    ``simulate(speed=3000, load=20, gravity=1, duration=0.5, method="dop853")``.
    """
    start = time.perf_counter()
    params = params or Params()
    settings = settings or SolverSettings()
    p_over = {k: v for k, v in overrides.items() if k in FIELDS or k == "variant"}
    s_over = {k: v for k, v in overrides.items() if k not in p_over}
    if p_over:
        base = params.to_dict()
        if "variant" in p_over:  # a named variant replaces every switch not given explicitly
            for key in VARIANTS["consistent"]:
                base.pop(key)
        params = Params.from_dict({**base, **p_over})
    if s_over:
        known = set(SOLVER_FIELDS) | {"atol"}
        for key in s_over:
            if key not in known:
                raise ParameterError(f"unknown parameter {key!r}{did_you_mean(key, known | set(FIELDS))}")
        settings = replace(settings, **s_over)
    times, states, stats = integrate(params, settings, progress=progress)
    ds = build_dataset(params, settings, times, states, stats)
    ds.attrs["wall_time"] = time.perf_counter() - start
    return ds


def build_dataset(params: Params, settings: SolverSettings, times: np.ndarray,
                  states: np.ndarray, stats: dict[str, Any]) -> xr.Dataset:
    """Sampled states, accelerations from the equations of motion, forces, metrics, attrs."""
    Z = params.Z
    nq = 3 * Z + 5
    L = K.layout(Z)
    p = params.to_array()
    accel = np.empty_like(states)
    forces = np.empty((times.size, K.N_ROLLER_FORCES, Z))
    K.observe(times, states, p, accel, forces)
    T, R = ("time",), ("time", "roller")
    data: dict[str, xr.Variable] = {}
    for ring, label in (("o", "outer ring and pedestal"), ("i", "inner ring and shaft")):
        for ax in ("x", "y"):
            i = L[f"{ax}_{ring}"]
            data[f"{ax}_{ring}"] = _var(states[:, i], T, "m", f"{label} displacement {ax}")
            data[f"v{ax}_{ring}"] = _var(states[:, nq + i], T, "m s-1", f"{label} velocity {ax}")
            data[f"a{ax}_{ring}"] = _var(accel[:, nq + i], T, "m s-2", f"{label} acceleration {ax}")
    data["cage_speed"] = _var(states[:, nq + L["phi_c"]], T, "rad s-1", "cage angular speed")
    data["spin_speed"] = _var(states[:, nq + L["eta"].start:nq + L["eta"].stop], R, "rad s-1",
                              "roller spin speed relative to its orbit frame")
    data["orbit_speed"] = _var(states[:, nq + L["w"].start:nq + L["w"].stop], R, "rad s-1",
                               "roller revolution speed")
    data["displacement"] = _var(states[:, L["d"]], R, "m", "roller radial displacement d_j")
    data["pocket_angle"] = _var(states[:, L["w"]] - states[:, [L["phi_c"]]], R, "rad",
                                "roller angle from its cage pocket centre")
    names = [("P_i", "inner race contact force"), ("P_o", "outer race contact force"),
             ("F_i", "inner race traction force"), ("F_o", "outer race traction force")]
    for k, (name, long_name) in enumerate(names):
        data[name] = _var(forces[:, k, :], R, "N", long_name)
    # ---- metrics (Sect 4.1 and Eqs 30-33)
    signals = ["ax_o", "ay_o", "ax_i", "ay_i"]
    sig = np.stack([data[s].values for s in signals])
    S = ("signal",)
    data["ptp"] = _var(M.ptp(sig), S, "m s-2", "peak-to-peak acceleration")
    data["rms"] = _var(M.rms(sig), S, "m s-2", "RMS acceleration")
    data["rm"] = _var(M.rectified_mean(sig), S, "m s-2", "rectified mean acceleration")
    data["kurtosis"] = _var(M.kurtosis(sig), S, "1", "kurtosis of acceleration (Pearson)")
    spin = data["spin_speed"].values.mean(axis=0)
    data["roller_slip"] = _var(M.slip_rate(params.spin_pure, spin), ("roller",), "%",
                               "roller slip rate, Eq 30, time mean per roller")
    data["roller_slip_rate"] = _var(M.slip_rate(params.spin_pure, spin.mean()), (), "%",
                                    "roller slip rate, Eq 30, mean over rollers and time")
    data["cage_slip_rate"] = _var(M.slip_rate(params.cage_pure, data["cage_speed"].values.mean()),
                                  (), "%", "cage slip rate, Eq 32, time mean")
    data["roller_displacement"] = _var(states[:, L["d"]].max(), (), "m",
                                       "largest roller radial displacement (Fig 10)")
    ds = xr.Dataset(data, coords={
        "time": ("time", times, {"units": "s", "long_name": "time"}),
        "roller": ("roller", np.arange(1, Z + 1), {"units": "1", "long_name": "roller number j"}),
        "signal": ("signal", np.array(signals, dtype=object), {"long_name": "acceleration signal"}),
    })
    attrs: dict[str, Any] = {f"param_{k}": v for k, v in params.to_dict().items()}
    attrs["param_ring_gravity"] = int(params.ring_gravity)
    attrs.update({f"solver_{k}": v for k, v in asdict(settings).items() if k != "atol"})
    attrs.update({f"solver_atol_{k}": v for k, v in settings.atol.items()})
    attrs.update(stats)
    attrs.update({"variant": params.variant, "bearstudy_version": __version__,
                  "title": f"bearstudy run: {params.speed:g} r/min, {params.load:g} N, "
                           f"{params.gravity:g} g, {params.variant} model",
                  "Conventions": "CF-1.10"})
    attrs.update({f"frequency_{k}": v for k, v in params.frequencies.items()})
    ds.attrs.update(attrs)
    return ds


def params_from_attrs(attrs: dict[str, Any]) -> Params:
    """The Params of a stored run."""
    values = {k[len("param_"):]: v for k, v in attrs.items() if k.startswith("param_")}
    values["ring_gravity"] = bool(values.get("ring_gravity", False))
    return Params.from_dict(values)
