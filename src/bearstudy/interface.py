"""The kernel's interface, declared once: parameter slots, state blocks, tolerance groups and the
stored forces and observables.  Light on purpose (no Numba, no NumPy): params, settings and the
workflow's planning import it.

Everything that used to be spelled by hand in several modules is derived from these tables:

* ``PARAMETERS``: the ``P_*`` slot constants and ``N_PARAMS`` (``kernels``), ``Params.to_array``;
* ``BLOCKS``: ``layout``, ``coords_of``, ``state_names`` (``kernels``), the tolerance vectors and the
  memory estimate (``settings``), the equilibrium's unknowns and their masses (``equilibrium``), the
  modal weights and energy groups (``modes``), the state variables of a run's dataset
  (``dataset.state_variables``);
* ``ATOL_GROUPS``: the solver's absolute tolerances (``settings``);
* ``ROLLER_FORCES``: ``N_ROLLER_FORCES``, the rows of ``kernels.observe`` (``_roller`` returns its
  forces in this order) and the per-roller force variables of the dataset;
* ``BODY_OUTPUTS``: the rows of ``kernels.observe_bodies`` and their dataset variables.

Adding a force: one row in ``ROLLER_FORCES``, its law (``laws``), its place in ``_roller``'s force
tuple and the RHS lines that use it.  Adding a state: one row in ``BLOCKS`` (size, tolerance
groups, inertia, modal group, the optional body that brings it) and the RHS lines that use it.
``tests/test_interface.py`` adds a dummy of each and finds it in every derived place.

Optional bodies: a block with ``body`` set exists only where that body is on
(``bodies_of(params)``); its states follow every always-present block, so the layout of the
paper's model (and of every stored run) is unchanged when it is off.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

# ------------------------------------------------------------------ parameter slots


@dataclass(frozen=True)
class Slot:
    """One entry of the flat parameter vector the kernel reads: its constant's name, what it is,
    and how ``Params`` fills it."""

    const: str
    doc: str
    fill: Callable[[Any], float]


def _cage_mass(p: Any) -> float:
    """The cage's mass [kg]: ``cage_mass``, or 0 for a thin ring at the pitch radius, I_c / r_m^2."""
    return p.cage_mass if p.cage_mass > 0 else p.I_c / p.r_m**2


def _pocket_mass(p: Any) -> float:
    m_cage = p.I_c / p.r_m**2  # the cage as a mass on the pitch circle (pocket damping's mass)
    return p.m * m_cage / (p.m + m_cage)


def _ehl(key: str) -> Callable[[Any], float]:
    """A constant of the lubricated laws (``Params._lubricated_constants``), 0 when dry."""
    return lambda p: p._lubricated_constants()[key] if p.lubrication == "ehl" else 0.0


def _land(key: str) -> Callable[[Any], float]:
    """A constant of the lubricated land (``Params._land_film_constants``), 0 unless the cage is a
    land-guided body and the contacts are lubricated."""
    return lambda p: (p._land_film_constants()[key]
                      if p.lubrication == "ehl" and p.cage_guidance in ("outer_land", "inner_land") else 0.0)


GUIDANCE = ("fixed", "roller", "outer_land", "inner_land")
DEFECTS = ("none", "outer", "inner", "roller")

#: Every slot of the parameter vector, in order (slot i is ``PARAMETERS[i]``); the first 40 are
#: those of round 2 in their old order.
PARAMETERS: tuple[Slot, ...] = (
    Slot("P_Z", "number of rollers Z", lambda p: p.Z),
    Slot("P_RR", "roller radius r_r [m]", lambda p: p.r_r),
    Slot("P_RM", "pitch radius r_m [m]", lambda p: p.r_m),
    Slot("P_RI", "inner raceway radius r_i [m]", lambda p: p.r_i),
    Slot("P_RO", "outer raceway radius r_o [m]", lambda p: p.r_o),
    Slot("P_M", "roller mass m, Eq 4 [kg]", lambda p: p.m),
    # Eq 1: m r_r^2 / 2 (solid) or m r_r^2 (as printed)
    Slot("P_JR", "roller inertia J [kg m2]",
         lambda p: (0.5 if p.roller_inertia == "solid" else 1.0) * p.m * p.r_r**2),
    Slot("P_MUC", "cage-roller friction coefficient mu_c", lambda p: p.mu_c),
    Slot("P_KC", "cage pocket stiffness k_c [N m-1]", lambda p: p.k_c),
    Slot("P_KI", "inner contact stiffness k_i", lambda p: p.k_i),
    Slot("P_KO", "outer contact stiffness k_o", lambda p: p.k_o),
    Slot("P_IC", "cage moment of inertia I_c [kg m2]", lambda p: p.I_c),
    Slot("P_K", "pedestal stiffness k [N m-1]", lambda p: p.k),
    Slot("P_C", "pedestal damping c [N s m-1]", lambda p: p.c),
    Slot("P_MIN", "shaft and inner ring mass [kg]", lambda p: p.m_in),
    Slot("P_MOUT", "outer ring and pedestal mass [kg]", lambda p: p.m_out),
    Slot("P_G", "gravitational acceleration [m s-2]", lambda p: p.gravity * p.g0),
    Slot("P_MUMAX", "traction coefficient at full slip", lambda p: p.mu_max),
    Slot("P_VSAT", "traction saturation slip speed [m s-1]", lambda p: p.v_sat),
    Slot("P_OMEGA", "shaft angular speed [rad s-1]", lambda p: p.omega_shaft),
    Slot("P_FA", "load amplitude F_a [N]", lambda p: p.load),
    Slot("P_LOAD_SINE", "1: Eq 26's sine load", lambda p: float(p.load_mode == "sine")),
    Slot("P_RING_G", "1: the rings' weight acts", lambda p: float(bool(p.ring_gravity))),
    Slot("P_BETA_PAPER", "1: Eq 5 as printed", lambda p: float(p.beta == "paper")),
    Slot("P_POCKET_ABS", "1: Eq 8, Eq 11 absolute angle", lambda p: float(p.pocket_angle == "absolute")),
    Slot("P_FSIGN", "sign of Eq 13, Eq 19", lambda p: 1.0 if p.friction_sign == "toward_rolling" else -1.0),
    Slot("P_OUTER_REL", "1: Eq 24 relative to the outer ring",
         lambda p: float(p.outer_contact == "relative")),
    Slot("P_SLIP_ROLLER", "1: Eq 14, Eq 20 with the roller's speed",
         lambda p: float(p.slip_speed == "roller")),
    # beyond the paper (docs/model.md: engineering bearing, defects); all 0 in the paper's variants
    Slot("P_GAP", "P_d/4 at each contact, Eq 18, Eq 24 [m]", lambda p: 0.25 * p.clearance),
    Slot("P_ZETA", "raceway contact damping ratio", lambda p: p.contact_damping),
    Slot("P_ZETA_POCKET", "pocket damping ratio", lambda p: p.pocket_damping),
    Slot("P_M_POCKET", "roller-cage reduced mass [kg]", _pocket_mass),
    Slot("P_UNBALANCE", "shaft unbalance m_u e [kg m]",
         lambda p: p.unbalance if p.load_mode == "unbalance" else 0.0),
    Slot("P_DEFECT", "defect kind (0 none, 1 outer, 2 inner, 3 roller)", lambda p: DEFECTS.index(p.defect)),
    Slot("P_DEFECT_ANGLE", "defect angle [rad]", lambda p: p.defect_angle),
    Slot("P_DEFECT_HALF", "defect half-width [m]", lambda p: 0.5 * p.defect_width),
    Slot("P_DEFECT_DEPTH", "defect depth [m]", lambda p: p.defect_depth),
    Slot("P_DEFECT_ROLLER", "defective roller (0-based)", lambda p: p.defect_roller - 1),
    # relative radius of curvature of roller and race (Harris: curvature sum) for the depth a roller
    # reaches into a narrow defect: convex-convex at the inner race, convex-concave at the outer
    Slot("P_DEFECT_R_IN", "roller-inner race relative radius [m]",
         lambda p: 1.0 / (1.0 / p.r_r + 1.0 / p.r_i)),
    Slot("P_DEFECT_R_OUT", "roller-outer race relative radius [m]",
         lambda p: 1.0 / (1.0 / p.r_r - 1.0 / p.r_o)),
    # the state layout, for the kernel (from BLOCKS)
    Slot("P_NQ", "number of coordinates nq", lambda p: coords_of(p.Z, bodies_of(p))),
    # the cage as a body (docs/model.md, cage body): all 0 with cage_guidance 'fixed'
    Slot("P_CAGE_BODY", "1: the cage centre moves", lambda p: float("cage" in bodies_of(p))),
    Slot("P_CAGE_X", "index of x_c in y (y_c next)",
         lambda p: layout(p.Z, bodies_of(p)).get("x_c", 0)),
    Slot("P_CAGE_MASS", "cage mass m_c [kg]", _cage_mass),
    Slot("P_CAGE_GUIDE", "cage guidance (0 fixed, 1 roller, 2 outer land, 3 inner land)",
         lambda p: GUIDANCE.index(p.cage_guidance)),
    Slot("P_CAGE_CLEAR", "radial guiding clearance of the land [m]", lambda p: p.cage_clearance),
    Slot("P_POCKET_HALF", "half the circumferential pocket clearance [m]",
         lambda p: 0.5 * p.pocket_clearance),
    Slot("P_CAGE_UNBAL", "cage unbalance m_u e [kg m]", lambda p: p.cage_unbalance),
    Slot("P_LAND_K", "land contact stiffness [N m-10/9]", lambda p: p.land_stiffness),
    Slot("P_LAND_ZETA", "land contact damping ratio", lambda p: p.land_damping),
    Slot("P_LAND_MU", "land friction coefficient", lambda p: p.land_friction),
    Slot("P_LAND_R", "land radius [m] (r_o outer land, r_i inner land)",
         lambda p: p.r_i if p.cage_guidance == "inner_land" else p.r_o),
    # lubricated contacts (docs/model.md, lubricated contacts): all 0 with lubrication 'dry'
    Slot("P_LUB", "1: EHL traction, rolling forces and drag", lambda p: float(p.lubrication == "ehl")),
    Slot("P_EHL_HALF_I", "inner contact half-width over sqrt(P) [m N-1/2]", _ehl("half_i")),
    Slot("P_EHL_HALF_O", "outer contact half-width over sqrt(P) [m N-1/2]", _ehl("half_o")),
    Slot("P_EHL_FILM_I", "inner central film factor (Pan & Hamrock)", _ehl("film_i")),
    Slot("P_EHL_FILM_O", "outer central film factor (Pan & Hamrock)", _ehl("film_o")),
    Slot("P_EHL_E", "reduced elastic modulus E' [Pa]", _ehl("E")),
    Slot("P_EHL_ETA0", "oil dynamic viscosity at the inlet [Pa s]", _ehl("eta0")),
    Slot("P_EHL_ALPHA", "pressure-viscosity coefficient [Pa-1]", _ehl("alpha")),
    Slot("P_EHL_THERM", "inlet thermal loading factor's constant", _ehl("therm")),
    Slot("P_EHL_LAM", "limiting traction coefficient", _ehl("lam")),
    Slot("P_EHL_G", "oil film shear modulus [Pa]", _ehl("G")),
    Slot("P_EHL_CAP", "zero-slip traction slope cap [kg s-1]", _ehl("cap")),
    Slot("P_RR_I", "inner rolling-force factor", _ehl("rr_i")),
    Slot("P_RR_O", "outer rolling-force factor", _ehl("rr_o")),
    Slot("P_DRAG", "roller drag factor", _ehl("drag")),
    Slot("P_CAGE_DRAG", "cage land drag factor", _ehl("cage")),
    Slot("P_LEN", "roller length l [m]", _ehl("len")),
    # the lubricated land of a land-guided cage body (docs/model.md, lubricated contacts): all 0
    # unless lubrication 'ehl' and cage_guidance 'outer_land' / 'inner_land'
    Slot("P_LAND_FILM", "land film factor mu R L^3 / c^2 (Ocvirk) [N s]", _land("film")),
    Slot("P_LAND_COUETTE", "land Couette factor 2 pi mu R^3 L / c [N m s]", _land("couette")),
    Slot("P_LAND_SQUEEZE_CAP", "cap of the land film's squeeze damping [N s m-1]", _land("cap")),
)

#: slot constant -> index
SLOTS: dict[str, int] = {s.const: i for i, s in enumerate(PARAMETERS)}
N_PARAMS = len(PARAMETERS)
globals().update(SLOTS)  # P_Z = 0, P_RR = 1, ...: module constants (kernels imports them by name)


def fill(params: Any, slots: Iterable[Slot] | None = None) -> list[float]:
    """The parameter vector's values (``Params.to_array`` makes it an array)."""
    return [float(s.fill(params)) for s in (PARAMETERS if slots is None else slots)]


# ------------------------------------------------------------------ tolerance groups
#: Absolute tolerance per state group (SI), whether rtol applies to the group, and its unit.
#: Angles are phases that grow without bound, so only an absolute error means anything for them.
ATOL_GROUPS: dict[str, tuple[float, bool, str]] = {
    "spin_angle": (1e-6, False, "rad"),
    "angle": (1e-10, False, "rad"),  # revolution and cage angles: pocket force k_c r_m = 1.9e6 N/rad
    "displacement": (1e-13, True, "m"),  # contact stiffness ~1e9 N/m: 1e-4 N
    "spin_speed": (1e-4, True, "rad s-1"),
    "angular_speed": (1e-4, True, "rad s-1"),
    "velocity": (1e-7, True, "m s-1"),
}

# ------------------------------------------------------------------ state blocks


@dataclass(frozen=True)
class Block:
    """One block of coordinates (its velocities follow at +nq): name, one per roller or one,
    tolerance groups of position and velocity, inertia (modal weights, equilibrium masses), the
    energy group the modal labels read, the optional body that brings it, whether the
    equilibrium solves it, and its dataset variables (position, velocity, acceleration)."""

    name: str
    per_roller: bool
    position: str
    velocity: str
    inertia: Callable[[Any], float]
    mode_group: str
    body: str = ""
    unknown: bool = False
    #: dataset variables: (kind 'q' | 'v' | 'a', variable name, units, long name)
    store: tuple[tuple[str, str, str, str], ...] = ()


def _ring(axis: str, ring: str, label: str) -> tuple[tuple[str, str, str, str], ...]:
    return (("q", f"{axis}_{ring}", "m", f"{label} displacement {axis}"),
            ("v", f"v{axis}_{ring}", "m s-1", f"{label} velocity {axis}"),
            ("a", f"a{axis}_{ring}", "m s-2", f"{label} acceleration {axis}"))


_OUTER, _INNER = "outer ring and pedestal", "inner ring and shaft"

#: Every block of the state, in order (Eq 1-3, Eq 25, Eq 27, Eq 28, then the optional bodies).
BLOCKS: tuple[Block, ...] = (
    Block("eta", True, "spin_angle", "spin_speed", lambda p: PARAMETERS[SLOTS["P_JR"]].fill(p), "spin",
          store=(("v", "spin_speed", "rad s-1", "roller spin speed relative to its orbit frame"),)),
    Block("w", True, "angle", "angular_speed", lambda p: p.m * p.r_m**2, "revolution",
          store=(("v", "orbit_speed", "rad s-1", "roller revolution speed"),)),
    Block("d", True, "displacement", "velocity", lambda p: p.m, "radial", unknown=True,
          store=(("q", "displacement", "m", "roller radial displacement d_j"),)),
    Block("x_i", False, "displacement", "velocity", lambda p: p.m_in, "inner", unknown=True,
          store=_ring("x", "i", _INNER)),
    Block("y_i", False, "displacement", "velocity", lambda p: p.m_in, "inner", unknown=True,
          store=_ring("y", "i", _INNER)),
    Block("phi_c", False, "angle", "angular_speed", lambda p: p.I_c, "cage",
          store=(("v", "cage_speed", "rad s-1", "cage angular speed"),)),
    Block("x_o", False, "displacement", "velocity", lambda p: p.m_out, "outer", unknown=True,
          store=_ring("x", "o", _OUTER)),
    Block("y_o", False, "displacement", "velocity", lambda p: p.m_out, "outer", unknown=True,
          store=_ring("y", "o", _OUTER)),
    # the cage as a body (docs/model.md, cage body)
    # (not solved by the equilibrium: it starts on its land or centred, equilibrium._cage_guess)
    Block("x_c", False, "displacement", "velocity", _cage_mass, "cage_centre", body="cage",
          store=_ring("x", "c", "cage centre")),
    Block("y_c", False, "displacement", "velocity", _cage_mass, "cage_centre", body="cage",
          store=_ring("y", "c", "cage centre")),
)


def bodies_of(params: Any) -> frozenset[str]:
    """The optional bodies a parameter set switches on: the cage centre ('cage'), and with a
    lubricated land-guided cage the land's oil film ('land_film': observables only, no states)."""
    if params.cage_guidance == "fixed":
        return frozenset()
    if params.lubrication == "ehl" and params.cage_guidance in ("outer_land", "inner_land"):
        return frozenset({"cage", "land_film"})
    return frozenset({"cage"})


def blocks(bodies: Iterable[str] = (), table: Iterable[Block] | None = None) -> list[Block]:
    """The blocks present with these optional bodies on."""
    on = set(bodies)
    return [b for b in (BLOCKS if table is None else table) if not b.body or b.body in on]


def layout(Z: int, bodies: Iterable[str] = (), table: Iterable[Block] | None = None) -> dict[str, Any]:
    """Index of each block in y (a slice for a per-roller block; add nq for its velocity), and nq."""
    out: dict[str, Any] = {}
    i = 0
    for b in blocks(bodies, table):
        if b.per_roller:
            out[b.name] = slice(i, i + Z)
            i += Z
        else:
            out[b.name] = i
            i += 1
    out["nq"] = i
    return out


def coords_of(Z: int, bodies: Iterable[str] = (), table: Iterable[Block] | None = None) -> int:
    """Number of coordinates nq (the state has nq positions, then nq velocities)."""
    return layout(Z, bodies, table)["nq"]


def per_component(Z: int, attr: str, bodies: Iterable[str] = (),
                  table: Iterable[Block] | None = None) -> list[Any]:
    """One value of ``attr`` (a Block field) per coordinate, in state order."""
    out = []
    for b in blocks(bodies, table):
        out += [getattr(b, attr)] * (Z if b.per_roller else 1)
    return out


def state_names(Z: int, bodies: Iterable[str] = (), table: Iterable[Block] | None = None) -> list[str]:
    """A readable name for every state component (for error messages)."""
    q: list[str] = []
    for b in blocks(bodies, table):
        q += [f"{b.name}[{j + 1}]" for j in range(Z)] if b.per_roller else [b.name]
    return q + ["d/dt " + name for name in q]


def tolerance_groups(Z: int, bodies: Iterable[str] = (), table: Iterable[Block] | None = None) -> list[str]:
    """The tolerance group of every state component (positions, then velocities)."""
    return (per_component(Z, "position", bodies, table) + per_component(Z, "velocity", bodies, table))


def unknowns(Z: int, bodies: Iterable[str] = (), table: Iterable[Block] | None = None) -> list[int]:
    """Indices in y of the coordinates the equilibrium solves (those whose accelerations it nulls)."""
    flags = per_component(Z, "unknown", bodies, table)
    return [i for i, f in enumerate(flags) if f]


def inertias(params: Any, bodies: Iterable[str] | None = None,
             table: Iterable[Block] | None = None) -> list[float]:
    """The mass or inertia of every coordinate, in state order."""
    bodies = bodies_of(params) if bodies is None else bodies
    out: list[float] = []
    for b in blocks(bodies, table):
        out += [float(b.inertia(params))] * (params.Z if b.per_roller else 1)
    return out


# ------------------------------------------------------------------ stored forces and observables


@dataclass(frozen=True)
class Output:
    """A force or observable the kernel computes per sample: name, units, long name, whether the
    dataset keeps it, and the optional body it belongs to."""

    name: str
    units: str
    long_name: str
    stored: bool = True
    body: str = ""


#: The per-roller forces, in the order ``kernels._roller`` returns them (``forces[k, n, j]``).
ROLLER_FORCES: tuple[Output, ...] = (
    Output("P_i", "N", "inner race contact force"),  # Eq 16, Eq 17
    Output("P_o", "N", "outer race contact force"),  # Eq 22, Eq 23
    Output("F_i", "N", "inner race traction force"),  # Eq 13, Eq 15
    Output("F_o", "N", "outer race traction force"),  # Eq 19, Eq 21
    Output("P_fc", "N", "front cage pocket force", stored=False),  # Eq 8, Eq 9
    Output("P_rc", "N", "rear cage pocket force", stored=False),  # Eq 11, Eq 12
    # the cage body's radial pocket force (docs/model.md, cage body; 0 without it)
    Output("P_cr", "N", "radial cage pocket force on the cage, outward", stored=False),
)
N_ROLLER_FORCES = len(ROLLER_FORCES)

#: The per-sample observables of the optional bodies, in the order ``kernels.observe_bodies``
#: writes them (``out[k, n]``).
BODY_OUTPUTS: tuple[Output, ...] = (
    Output("cage_land_force", "N", "cage-land contact normal force", body="cage"),
    Output("cage_land_friction", "N", "cage-land friction force on the cage, along its rotation",
           body="cage"),
    # the guiding land's oil film (docs/model.md, lubricated contacts; kernels._land_film)
    Output("cage_land_film_force", "N", "magnitude of the guiding land's oil film force on the cage "
           "(Ocvirk short bearing, laws.short_bearing)", body="land_film"),
    Output("cage_land_film_moment", "N m", "Couette moment of the guiding land's oil film on the cage, "
           "along its rotation (laws.land_couette)", body="land_film"),
    Output("cage_land_film_fx", "N", "land film force on the cage, x", stored=False, body="land_film"),
    Output("cage_land_film_fy", "N", "land film force on the cage, y", stored=False, body="land_film"),
)
N_BODY_OUTPUTS = len(BODY_OUTPUTS)


def stored_outputs(table: Iterable[Output], bodies: Iterable[str] = ()) -> list[tuple[int, Output]]:
    """(row, output) of the outputs a dataset keeps with these bodies on."""
    on = set(bodies)
    return [(k, o) for k, o in enumerate(table) if o.stored and (not o.body or o.body in on)]
