"""Model parameters: Table 1 of the paper, the operating point and the model variant.

One definition (``FIELDS``) serves the Python API, the CLI and the workflow config: each
field has its unit, a long name, and an allowed range or set of choices.  A bad value raises
:class:`ParameterError` naming the field, the value and what is allowed; an unknown key gets a
"did you mean".  All values are SI inside, except the shaft speed (r/min, as in the paper) and
gravity (a multiple of ``g0``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np


class ParameterError(ValueError):
    """A parameter is out of its allowed range, of the wrong type, or unknown."""


def did_you_mean(key: str, known: Any) -> str:
    """'; did you mean 'x'?' for the closest known name, or '' when none is close."""
    near = difflib.get_close_matches(key, sorted(known), n=1)
    return f"; did you mean {near[0]!r}?" if near else ""


@dataclass(frozen=True)
class Field:
    unit: str
    long_name: str
    lo: float | None = None  # lower bound
    hi: float | None = None  # upper bound
    lo_open: bool = True  # lower bound excluded
    hi_open: bool = False
    choices: tuple[str, ...] | None = None
    integer: bool = False

    def allowed(self) -> str:
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        kind = "an integer" if self.integer else "a finite number"
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        return kind + (" " + " and ".join(parts) if parts else "")

    def check(self, name: str, value: Any) -> Any:
        given = value

        def fail() -> ParameterError:
            return ParameterError(f"{name} = {given!r} is invalid: allowed is {self.allowed()}")

        if self.choices is not None:
            if value not in self.choices:
                raise fail()
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise fail()
        if not math.isfinite(float(value)):  # before int(): int(inf) raises OverflowError
            raise fail()
        if self.integer:
            if float(value) != int(value):
                raise fail()
            value = int(value)
        else:
            value = float(value)
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            raise fail()
        if self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi):
            raise fail()
        return value


_POS = dict(lo=0.0)  # strictly positive
_NONNEG = dict(lo=0.0, lo_open=False)

#: Every model parameter: its unit, long name and allowed range.  Defaults are in ``Params``.
FIELDS: dict[str, Field] = {
    # Table 1 (structural parameters)
    "r_r": Field("m", "roller radius", **_POS),
    "r_m": Field("m", "pitch radius", **_POS),
    "r_i": Field("m", "inner raceway radius", **_POS),
    "r_o": Field("m", "outer raceway radius", **_POS),
    "l": Field("m", "roller length", **_POS),
    "rho": Field("kg m-3", "roller density", **_POS),
    "mu_c": Field("1", "cage-roller friction coefficient", lo=0.0, hi=1.0, lo_open=False),
    "k_c": Field("N m-1", "cage pocket contact stiffness", **_POS),
    "k_i": Field("N m-10/9", "inner race-roller contact stiffness", **_POS),
    "k_o": Field("N m-10/9", "outer race-roller contact stiffness", **_POS),
    "I_c": Field("kg m2", "cage moment of inertia", **_POS),
    "k": Field("N m-1", "pedestal stiffness", **_NONNEG),
    "c": Field("N s m-1", "pedestal damping coefficient", **_NONNEG),
    "m_in": Field("kg", "mass of shaft and inner ring", **_POS),
    "m_out": Field("kg", "mass of outer ring and pedestal", **_POS),
    "g0": Field("m s-2", "standard gravitational acceleration", **_POS),
    # Eqs 15 and 21: mu = mu_max |dv| / v_sat below v_sat, mu_max above
    "mu_max": Field("1", "raceway traction coefficient at full slip (Eqs 15, 21)", lo=0.0, hi=1.0,
                    lo_open=False),
    "v_sat": Field("m s-1", "slip speed at which raceway traction saturates (Eqs 15, 21)", **_POS),
    "Z": Field("1", "number of rollers", lo=3, hi=100, lo_open=False, integer=True),
    # operating point
    "speed": Field("r/min", "shaft speed n", lo=0.0, hi=1e5, lo_open=False),
    "load": Field("N", "vertical load amplitude F_a"),
    "gravity": Field("g0", "gravitational acceleration as a multiple of g0", lo=0.0, hi=100.0, lo_open=False),
    "load_mode": Field("", "load time history", choices=("sine", "constant")),
    "ring_gravity": Field("", "weight of the rings acts too (the paper: rollers only)",
                          choices=(False, True)),
    # variant switches, one per ambiguity in the paper (docs/model.md)
    "beta": Field("", "(a) roller angle of Eq 5", choices=("integrated", "paper")),
    "pocket_angle": Field("", "(b) angle in Eqs 8, 11", choices=("own_pocket", "absolute")),
    "friction_sign": Field("", "(c) sign of Eqs 13, 19", choices=("toward_rolling", "paper")),
    "outer_contact": Field("", "(d) outer deflection of Eq 24", choices=("relative", "paper")),
    "roller_inertia": Field("", "(e) roller inertia of Eq 1", choices=("solid", "paper")),
    "slip_speed": Field("", "(g) revolution speed in Eqs 14, 20", choices=("roller", "cage")),
}

#: The variant switches and their values in the two named variants.
VARIANTS: dict[str, dict[str, str]] = {
    "consistent": {
        "beta": "integrated",
        "pocket_angle": "own_pocket",
        "friction_sign": "toward_rolling",
        "outer_contact": "relative",
        "roller_inertia": "solid",
        "slip_speed": "roller",
    },
    "paper": {
        "beta": "paper",
        "pocket_angle": "own_pocket",  # the absolute reading cannot run: docs/model.md (b)
        "friction_sign": "paper",
        "outer_contact": "paper",
        "roller_inertia": "paper",
        "slip_speed": "cage",
    },
}

GEOMETRY_TOL = 1e-6  # m: r_o - r_i = 2 r_r and r_m = (r_i + r_o)/2 to this tolerance


@dataclass(frozen=True)
class Params:
    """All model parameters.  Defaults: Table 1 of the paper and the Sect 3 validation case."""

    r_r: float = 3.39e-3
    r_m: float = 19.10e-3
    r_i: float = 15.71e-3
    r_o: float = 22.49e-3
    l: float = 6.48e-3
    rho: float = 7810.0
    mu_c: float = 0.002
    k_c: float = 1e8
    k_i: float = 6.02e9
    k_o: float = 6.02e9
    I_c: float = 0.85e-6
    k: float = 1.5e7
    c: float = 1.8e3
    m_in: float = 7.25
    m_out: float = 6.97
    g0: float = 9.8
    mu_max: float = 0.002
    v_sat: float = 0.05
    Z: int = 13
    speed: float = 3000.0
    load: float = 20.0
    gravity: float = 1.0
    load_mode: str = "sine"
    ring_gravity: bool = False
    beta: str = "integrated"
    pocket_angle: str = "own_pocket"
    friction_sign: str = "toward_rolling"
    outer_contact: str = "relative"
    roller_inertia: str = "solid"
    slip_speed: str = "roller"

    def __post_init__(self) -> None:
        for name, spec in FIELDS.items():
            object.__setattr__(self, name, spec.check(name, getattr(self, name)))
        self._check_geometry()

    def _check_geometry(self) -> None:
        if not self.r_i < self.r_m < self.r_o:
            raise ParameterError(
                f"r_i = {self.r_i:g}, r_m = {self.r_m:g}, r_o = {self.r_o:g} m are invalid: "
                "allowed is r_i < r_m < r_o"
            )
        if abs(self.r_o - self.r_i - 2 * self.r_r) > GEOMETRY_TOL:
            raise ParameterError(
                f"r_r = {self.r_r:g} m is invalid: the model has no radial clearance, so allowed is "
                f"r_r = (r_o - r_i)/2 = {(self.r_o - self.r_i) / 2:g} m (within {GEOMETRY_TOL:g} m)"
            )
        if abs(self.r_m - 0.5 * (self.r_i + self.r_o)) > GEOMETRY_TOL:
            raise ParameterError(
                f"r_m = {self.r_m:g} m is invalid: allowed is r_m = (r_i + r_o)/2 = "
                f"{0.5 * (self.r_i + self.r_o):g} m (within {GEOMETRY_TOL:g} m)"
            )
        limit = self.r_m * math.sin(math.pi / self.Z)
        if self.r_r >= limit:
            raise ParameterError(
                f"Z = {self.Z} is invalid: {self.Z} rollers of radius {self.r_r:g} m do not fit on the "
                f"pitch circle; allowed is r_r < r_m sin(pi/Z) = {limit:g} m"
            )

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, values: dict[str, Any], variant: str | None = None) -> Params:
        """Build from a mapping; ``variant`` ('consistent' or 'paper') presets the switches,
        explicit keys in ``values`` override it.  Unknown keys are rejected with a suggestion."""
        values = dict(values)
        if "variant" in values:
            variant = values.pop("variant")
        unknown = [key for key in values if key not in FIELDS]
        if unknown:
            key = unknown[0]
            hint = did_you_mean(key, [*FIELDS, "variant"]) or f"; known are {', '.join(FIELDS)}"
            raise ParameterError(f"unknown parameter {key!r}{hint}")
        merged: dict[str, Any] = {}
        if variant is not None:
            if variant not in VARIANTS:
                raise ParameterError(
                    f"variant = {variant!r} is invalid: allowed is one of "
                    + ", ".join(repr(v) for v in VARIANTS)
                )
            merged.update(VARIANTS[variant])
        merged.update(values)
        return cls(**merged)

    def replace(self, **changes: Any) -> Params:
        return Params.from_dict({**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def variant(self) -> str:
        """'consistent', 'paper', or 'custom' for a mix of switches."""
        switches = {key: getattr(self, key) for key in VARIANTS["consistent"]}
        for name, preset in VARIANTS.items():
            if switches == preset:
                return name
        return "custom"

    # ----------------------------------------------------------------- derived quantities
    @property
    def m(self) -> float:
        """Roller mass, Eq. 4."""
        return self.rho * math.pi * self.r_r**2 * self.l

    @property
    def omega_shaft(self) -> float:
        """Shaft angular speed [rad/s]."""
        return 2.0 * math.pi * self.speed / 60.0

    @property
    def spin_pure(self) -> float:
        """Roller spin speed under pure rolling [rad/s], Eq. 31."""
        return math.pi * self.speed / 60.0 * self.r_i * self.r_o / (self.r_r * self.r_m)

    @property
    def cage_pure(self) -> float:
        """Cage speed under pure rolling [rad/s], Eq. 33."""
        return math.pi * self.speed / 60.0 * (self.r_m - self.r_r) / self.r_m

    @property
    def frequencies(self) -> dict[str, float]:
        """Characteristic frequencies [Hz] under pure rolling: shaft, cage (FTF), roller pass on
        the outer race (BPFO = Z f_cage) and on the inner race (BPFI = Z (f_shaft - f_cage))."""
        f_shaft = self.speed / 60.0
        f_cage = self.cage_pure / (2 * math.pi)
        return {
            "shaft": f_shaft,
            "cage": f_cage,
            "bpfo": self.Z * f_cage,
            "bpfi": self.Z * (f_shaft - f_cage),
        }

    def to_array(self) -> np.ndarray:
        """The flat float64 parameter vector that the jitted kernel reads (layout: kernels.P_*)."""
        from . import kernels as K

        p = np.zeros(K.N_PARAMS)
        p[K.P_Z] = self.Z
        p[K.P_RR], p[K.P_RM], p[K.P_RI], p[K.P_RO] = self.r_r, self.r_m, self.r_i, self.r_o
        p[K.P_M] = self.m
        inertia_factor = 0.5 if self.roller_inertia == "solid" else 1.0  # Eq. 1: m r_r^2 / 2 or m r_r^2
        p[K.P_JR] = inertia_factor * self.m * self.r_r**2
        p[K.P_MUC], p[K.P_KC] = self.mu_c, self.k_c
        p[K.P_KI], p[K.P_KO] = self.k_i, self.k_o
        p[K.P_IC], p[K.P_K], p[K.P_C] = self.I_c, self.k, self.c
        p[K.P_MIN], p[K.P_MOUT] = self.m_in, self.m_out
        p[K.P_G] = self.gravity * self.g0
        p[K.P_MUMAX], p[K.P_VSAT] = self.mu_max, self.v_sat
        p[K.P_OMEGA] = self.omega_shaft
        p[K.P_FA] = self.load
        p[K.P_LOAD_SINE] = 1.0 if self.load_mode == "sine" else 0.0
        p[K.P_RING_G] = 1.0 if self.ring_gravity else 0.0
        p[K.P_BETA_PAPER] = 1.0 if self.beta == "paper" else 0.0
        p[K.P_POCKET_ABS] = 1.0 if self.pocket_angle == "absolute" else 0.0
        p[K.P_FSIGN] = 1.0 if self.friction_sign == "toward_rolling" else -1.0
        p[K.P_OUTER_REL] = 1.0 if self.outer_contact == "relative" else 0.0
        p[K.P_SLIP_ROLLER] = 1.0 if self.slip_speed == "roller" else 0.0
        return p
