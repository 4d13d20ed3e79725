"""Integration and sampling settings of one run: ``SolverSettings`` and its field table.

``SOLVER_FIELDS`` is the one definition of every setting (unit, long name, allowed range,
default); the dataclass, the CLI options of ``bearstudy simulate`` and the config check of the
workflow are derived from it.  Light on purpose: importing this module loads neither Numba nor
the integrators, so that planning a workflow and ``bearstudy --help`` stay fast.
"""

from __future__ import annotations

import ast
import math
import sys
from dataclasses import field, make_dataclass, replace
from importlib import resources

import numpy as np

from .params import Field, ParameterError


def _integrator_methods() -> tuple[str, ...]:
    """``integrators.METHODS``, the one list of method names.  Importing the integrators loads
    Numba and scipy.integrate (about 1 s), so unless they are loaded already the tuple literal is
    read from the module's source; tests/test_settings.py checks that both agree."""
    module = sys.modules.get("bearstudy.integrators")
    if module is not None:
        return tuple(module.METHODS)
    tree = ast.parse(resources.files("bearstudy").joinpath("integrators.py").read_text())
    for node in tree.body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and getattr(node.targets[0], "id", None) == "METHODS"):
            return tuple(ast.literal_eval(node.value))
    raise ImportError("bearstudy.integrators defines no METHODS tuple")


METHODS: tuple[str, ...] = _integrator_methods()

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

#: Every solver setting: unit, long name, allowed range and default (chosen by convergence:
#: docs/model.md).  ``SolverSettings`` is generated from this table: a setting is one line here.
SOLVER_FIELDS: dict[str, Field] = {
    "duration": Field("s", "simulated time", lo=0.0, hi=1e4, default=1.0),
    "settle": Field("s", "settling time discarded before sampling", lo=0.0, lo_open=False, default=0.2),
    "sample_rate": Field("Hz", "output sample rate", lo=0.0, hi=1e7, default=20000.0),
    "method": Field("", "integrator", choices=METHODS, default="dop853"),
    "rtol": Field("1", "relative tolerance", lo=1e-14, hi=1.0, lo_open=False, hi_open=True, default=1e-7),
    "atol_scale": Field("1", "factor on every absolute tolerance", lo=0.0, hi=1e6, default=1.0),
    "h": Field("s", "RK4 step size", lo=0.0, hi=1.0, default=2e-7),
    "max_step": Field("s", "largest step of the adaptive methods", lo=0.0, default=1e-4),
    "max_steps": Field("1", "step budget", lo=0, integer=True, default=200_000_000),
    "initial": Field("", "initial state", choices=("equilibrium", "zero"), default="equilibrium"),
}

MAX_SAMPLES = 20_000_000  # memory guard on the sampled state (88 doubles each)

class _SettingsBase:
    """What SolverSettings does beyond its fields: the checks across fields, the sample times
    and the tolerance vectors."""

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
        """Per-component atol and rtol vectors for the error norm (state layout: kernels)."""
        groups = (["spin_angle"] * Z + ["angle"] * Z + ["displacement"] * Z
                  + ["displacement", "displacement", "angle", "displacement", "displacement"])
        vel = {"spin_angle": "spin_speed", "angle": "angular_speed", "displacement": "velocity"}
        groups = groups + [vel[g] for g in groups]
        atol = np.array([self.atol[g] for g in groups]) * self.atol_scale
        rtol = np.array([self.rtol if ATOL_GROUPS[g][1] else 0.0 for g in groups])
        return atol, rtol

    def tighter(self, factor: float) -> _SettingsBase:
        """The same settings with rtol and every atol divided by ``factor``."""
        return replace(self, rtol=self.rtol / factor, atol_scale=self.atol_scale / factor,
                       h=self.h / factor ** 0.25)


def _make_settings() -> type:
    fields = [(name, type(spec.default), field(default=spec.default))
              for name, spec in SOLVER_FIELDS.items()]
    fields.append(("atol", dict, field(default_factory=lambda: {k: v[0] for k, v in ATOL_GROUPS.items()})))
    cls = make_dataclass("SolverSettings", fields, bases=(_SettingsBase,), frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = ("Integration and sampling settings, one field per entry of ``SOLVER_FIELDS`` (unit, "
                   "range and default there; defaults chosen by convergence: docs/model.md), and "
                   "``atol``: state group of ``ATOL_GROUPS`` -> absolute tolerance (the groups not "
                   "given keep their default).")
    return cls


#: The solver settings, generated from ``SOLVER_FIELDS``.
SolverSettings = _make_settings()
