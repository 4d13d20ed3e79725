"""Closed-form bearing theory that the model is checked against (nothing here feeds the model).

**Rigid-ring load distribution with radial clearance** (Harris & Kotzalas, *Rolling Bearing
Analysis*, 5th ed., 2006, vol. 1, Sect 7.2; line contact, load-deflection exponent n = 10/9).
Rigid rings displaced by delta_r against each other along the load close the diametral clearance
P_d/2 on the radius and compress the roller at angle psi from the load line by
delta(psi) = delta_r cos(psi) - P_d/2.  With Q = K_n delta^n (K_n: the roller's inner and outer
contacts in series, :func:`contact_constant`) and Q_max = K_n (delta_r - P_d/2)^n at psi = 0:

* Q(psi) = Q_max [1 - (1 - cos psi) / (2 eps)]^n inside the load zone |psi| < psi_l, 0 outside
* eps = (1 - P_d / (2 delta_r)) / 2 (the load-distribution factor), cos psi_l = P_d / (2 delta_r)
* F_r = Z Q_max J_r(eps), J_r = (1/2pi) int_{-psi_l}^{psi_l} [...]^n cos psi dpsi (continuous) or
  (1/Z) sum_j [...]^n cos psi_j for Z rollers at the angles psi_j (discrete)

:func:`harris_load_zone` solves F_r for delta_r (scipy ``brentq``) and returns the whole zone.
Harris tabulates J_r(0.5) = 0.2453 for n = 1.1 (Table 7.1); tests/test_studies_engineering.py
checks that, and tests/test_engineering.py checks the model's static equilibrium against the
discrete form to 0.1 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from .params import ParameterError

#: Load-deflection exponent of a line contact (Eq 16, Eq 22: Q = k delta^(10/9)).
N_LINE = 10.0 / 9.0


def contact_constant(k_i: float, k_o: float, n: float = N_LINE) -> float:
    """K_n of a roller's inner and outer contacts in series (Harris Sect 7.2): the deflections
    add, delta = (Q/k_i)^(1/n) + (Q/k_o)^(1/n), so Q = K_n delta^n with
    K_n = (k_i^(-1/n) + k_o^(-1/n))^(-n)."""
    return (k_i ** (-1.0 / n) + k_o ** (-1.0 / n)) ** (-n)


def load_zone_angle(eps: float) -> float:
    """Half-angle psi_l [rad] of the load zone for the load-distribution factor eps:
    cos psi_l = 1 - 2 eps (pi: every roller loaded, eps >= 1)."""
    return math.pi if eps >= 1.0 else math.acos(1.0 - 2.0 * eps)


def distribution(psi: np.ndarray | float, eps: float, n: float = N_LINE) -> np.ndarray:
    """Q(psi)/Q_max = [1 - (1 - cos psi)/(2 eps)]^n inside the load zone, 0 outside."""
    inner = 1.0 - (1.0 - np.cos(psi)) / (2.0 * eps)
    return np.clip(inner, 0.0, None) ** n


def load_integral(eps: float, n: float = N_LINE, psi: np.ndarray | None = None) -> float:
    """Harris' radial load integral J_r(eps): continuous (``psi`` None) or for rollers at the
    angles ``psi`` [rad] from the load line."""
    if psi is not None:
        psi = np.asarray(psi, dtype=float)
        return float(np.sum(distribution(psi, eps, n) * np.cos(psi)) / psi.size)
    psi_l = load_zone_angle(eps)
    value = quad(lambda s: float(distribution(s, eps, n)) * math.cos(s), -psi_l, psi_l)[0]
    return value / (2.0 * math.pi)


@dataclass(frozen=True)
class LoadZone:
    """Harris' rigid-ring load zone for one radial load: the relative ring displacement
    ``delta_r`` [m], ``eps``, the largest roller load ``q_max`` [N] and the half-angle ``psi_l``."""

    F_r: float
    clearance: float
    Z: int
    K_n: float
    n: float
    delta_r: float
    eps: float
    q_max: float
    psi_l: float

    def load(self, psi: np.ndarray | float) -> np.ndarray:
        """Roller load Q(psi) [N] at the angle psi [rad] from the load line."""
        return self.q_max * distribution(psi, self.eps, self.n)

    def mean_load(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The mean of Q over each angle interval [lo, hi] [rad]: what a time mean of the
        load of rollers passing through a bin of the angle reads."""
        lo, hi = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
        out = np.empty(lo.shape)
        for i, (a, b) in enumerate(zip(lo.ravel(), hi.ravel(), strict=True)):
            kinks = [p for p in (-self.psi_l, self.psi_l) if a < p < b] or None  # the zone's edges
            out.flat[i] = quad(lambda s: float(self.load(s)), a, b, points=kinks)[0] / (b - a)
        return out


def harris_load_zone(F_r: float, clearance: float, Z: int, K_n: float, n: float = N_LINE,
                     psi: np.ndarray | None = None) -> LoadZone:
    """Solve F_r = Z Q_max J_r(eps) for the relative ring displacement delta_r (module
    docstring): ``F_r`` radial load [N] > 0, ``clearance`` the diametral clearance P_d [m] >= 0,
    ``Z`` rollers, ``K_n`` [N m^-n]; ``psi`` the roller angles for the discrete J_r (None: the
    continuous integral)."""
    if not (math.isfinite(F_r) and F_r > 0):
        raise ParameterError(f"F_r = {F_r!r} N is invalid: allowed is a finite number > 0")
    if not (math.isfinite(clearance) and clearance >= 0):
        raise ParameterError(f"clearance = {clearance!r} m is invalid: allowed is a finite number >= 0")
    half = 0.5 * clearance

    def eps_of(delta_r: float) -> float:
        return 0.5 * (1.0 - half / delta_r)

    def residual(delta_r: float) -> float:
        return Z * K_n * (delta_r - half) ** n * load_integral(eps_of(delta_r), n, psi) - F_r

    lo = half * (1.0 + 1e-12) if half > 0 else 1e-15
    hi = half + 1e-6
    while residual(hi) < 0:
        hi = half + 10.0 * (hi - half)
        if hi > 1.0:
            raise ParameterError(f"F_r = {F_r:g} N is invalid: no displacement below 1 m carries it")
    delta_r = brentq(residual, lo, hi, xtol=1e-16, rtol=1e-14)
    eps = eps_of(delta_r)
    return LoadZone(float(F_r), float(clearance), int(Z), float(K_n), float(n), float(delta_r), eps,
                    float(K_n * (delta_r - half) ** n), load_zone_angle(eps))


@dataclass(frozen=True)
class BinnedLoadZone:
    """Harris' discrete load zone averaged over the roller set's phase, on angle bins: what the
    time mean of the roller loads in each bin reads when the rollers turn at a uniform speed."""

    edges: np.ndarray  # bin edges [rad] from the load line
    mean_load: np.ndarray  # mean roller load in each bin [N]
    delta_r: float  # phase mean of the relative ring displacement [m]
    psi_l: float  # phase mean of the load zone's half-angle [rad]
    q_max: float  # largest roller load over the phases [N]


def binned_load_zone(F_r: float, clearance: float, Z: int, K_n: float, edges: np.ndarray,
                     n: float = N_LINE, phases: int = 64) -> BinnedLoadZone:
    """:func:`harris_load_zone` for Z discrete rollers at ``phases`` positions of the roller set
    spread evenly over one roller pitch, each roller's load added to the bin of ``edges`` [rad]
    (from -pi to pi about the load line) that holds it, and divided by how many rollers fell into
    the bin.  With a load zone narrower than a few roller pitches the continuous J_r does not
    hold (one or two rollers carry the load); this discrete, phase-averaged form does."""
    edges = np.asarray(edges, dtype=float)
    total = np.zeros(edges.size - 1)
    count = np.zeros(edges.size - 1)
    deltas, angles, q_max = [], [], 0.0
    for phi in (np.arange(phases) + 0.5) / phases * (2.0 * math.pi / Z):
        psi = (phi + 2.0 * math.pi * np.arange(Z) / Z + math.pi) % (2.0 * math.pi) - math.pi
        zone = harris_load_zone(F_r, clearance, Z, K_n, n, psi)
        q = zone.load(psi)
        k = np.clip(np.searchsorted(edges, psi, side="right") - 1, 0, edges.size - 2)
        np.add.at(total, k, q)
        np.add.at(count, k, 1.0)
        deltas.append(zone.delta_r)
        angles.append(zone.psi_l)
        q_max = max(q_max, float(q.max()))
    with np.errstate(invalid="ignore"):
        mean = np.where(count > 0, total / np.where(count > 0, count, 1.0), np.nan)
    return BinnedLoadZone(edges, mean, float(np.mean(deltas)), float(np.mean(angles)), q_max)
