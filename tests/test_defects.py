"""Local defects (docs/model.md, defects): the profile's geometry, the integrator's handling of
the impacts, and the diagnostic signal: envelope lines at the effective defect frequencies."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bearstudy import Params, SolverSettings
from bearstudy import kernels as K
from bearstudy import laws as L
from bearstudy.envelope import add_envelope
from bearstudy.params import ParameterError
from bearstudy.simulate import integrate, simulate

Z = 13
RUN = dict(variant="engineering", load=200.0, duration=0.45, settle=0.05, sample_rate=50000)
DEFECT = dict(defect_width=1e-3, defect_depth=5e-5)
#: the line each defect must show: BPFO, BPFI, and 2 BSF for a roller (it strikes both races)
LINE = {"outer": "bpfo", "inner": "bpfi", "roller": "2bsf"}
#: how much stronger the defect's line is than the healthy bearing's at that frequency.  A healthy
#: bearing with clearance has a BPFO line of its own: the rollers passing the load zone vary its
#: compliance (Sunnersjo 1978, J. Sound Vib. 58(3)), so the outer race's contrast is the smallest.
CONTRAST = {"outer": 5.0, "inner": 50.0, "roller": 50.0}
#: the signal each line is read in: the outer defect sits in the load zone (defect_angle -pi/2) and
#: strikes along the load, y; across it, x carries the rattling of the unloaded rollers in the
#: clearance, whose healthy BPFO line moves between hosts by x5 (docs/diagnose.md: the healthy
#: bearing's BPFO line; measured contrast in x 0.94 and 4.7 on one host, in y 61)
ENVELOPE_SIGNAL = {"outer": "ay_o", "inner": "ax_o", "roller": "ax_o"}


# ------------------------------------------------------------------ the profile
def test_narrow_defect_depth_is_limited_by_the_curvature():
    """A circle of radius R spanning a defect of half-width a sinks at most the sagitta
    R - sqrt(R^2 - a^2) (Sawalhi & Randall 2008): a deep narrow defect is felt by that much only,
    a shallow wide one by its depth."""
    R, a = 4e-3, 0.5e-3
    sagitta = R - math.sqrt(R**2 - a**2)
    assert L.defect_drop(0.0, a, 1e-3, R) == pytest.approx(sagitta, rel=1e-12)  # deep: curvature
    assert L.defect_drop(0.0, a, 1e-5, R) == 1e-5  # shallow: its depth
    assert L.defect_drop(0.0, 3e-3, 5e-5, R) == 5e-5  # wide: its depth
    assert L.defect_drop(a * 1.0001, a, 1e-3, R) == 0.0 and L.defect_drop(-a, a, 1e-3, R) == 0.0


def test_profile_enters_with_zero_slope_and_is_continuous():
    """Near each edge the drop rises as u^2 / 2R (u the distance past the edge): no step, and no
    kink at entry; sampled finely the profile never jumps by more than its slope allows."""
    R, a, h = 4e-3, 0.5e-3, 5e-5
    x = np.linspace(-1.2 * a, 1.2 * a, 200001)
    drop = np.array([L.defect_drop(v, a, h, R) for v in x])
    dx = x[1] - x[0]
    max_slope = a / math.sqrt(R**2 - a**2)  # the circle's slope at the deepest point
    assert np.max(np.abs(np.diff(drop))) <= max_slope * dx * (1 + 1e-6)
    u = 1e-6
    assert L.defect_drop(-a + u, a, h, R) == pytest.approx(u**2 / (2 * R), rel=1e-3)


def test_the_kernel_loses_exactly_the_drop_over_an_outer_defect():
    """With the roller's contact line over the defect centre its outer deflection is less by the
    drop, and the load falls accordingly; elsewhere nothing changes."""
    base = Params(load=100.0, load_mode="constant", gravity=0.0)
    y = np.zeros(2 * (3 * Z + 5))
    y[2 * Z:3 * Z] = 3e-7  # every roller pressed 0.3 um into the outer race
    beta0 = 0.0  # roller 1 sits at beta = 0
    healthy = np.empty((1, K.N_ROLLER_FORCES, Z))
    defective = np.empty((1, K.N_ROLLER_FORCES, Z))
    shallow = base.replace(defect="outer", defect_angle=beta0, defect_width=1e-3, defect_depth=1e-7)
    for P, out in ((base, healthy), (shallow, defective)):
        K.observe(np.zeros(1), y[None].copy(), P.to_array(), np.empty((1, y.size)), out)
    assert defective[0, 1, 0] == pytest.approx(L.hertz(base.k_o, 3e-7 - 1e-7), rel=1e-12)
    np.testing.assert_array_equal(defective[0, 1, 1:], healthy[0, 1, 1:])


@pytest.mark.parametrize("values, match", [
    ({"defect_width": 0.0}, "defect_width = 0.0 is invalid"),
    ({"defect_width": 9.5e-3}, "defect_width = 0.0095 m is invalid: allowed is 0 < defect_width < the"),
    ({"defect_depth": -1e-6}, "defect_depth = -1e-06 is invalid"),
    ({"defect": "cage"}, "defect = 'cage' is invalid: allowed is one of 'none', 'outer', 'inner', 'roller'"),
    ({"defect": "roller", "defect_roller": 14}, "defect_roller = 14 is invalid: allowed is an integer from"),
    ({"defect": "roller", "defect_roller": 0}, "defect_roller = 0 is invalid"),
])
def test_bad_defect_values_get_a_named_error(values, match):
    with pytest.raises(ParameterError, match=match):
        Params.from_dict({"defect": "outer", **values})


# ------------------------------------------------------------------ the integrator
def test_halving_the_step_changes_the_impact_force_little():
    """The step is limited to 1/20 of a defect crossing; halving that limit (and the tolerance
    tenfold) moves the largest outer contact force of the first impacts by under 3 %.  The first
    five rollers' impacts (5-17 ms) agree to 1 % whatever the setting or the rounding; the later
    ones (19-30 ms) differ by up to 40 % from one rounding to another at any setting (the
    rollers' rattling after the impacts: docs/model.md, the step near a defect), so the test
    reads the impacts before 18 ms."""
    P = Params.from_dict({"load": 200.0, "defect": "outer", **DEFECT}, variant="engineering")
    peaks = []
    crossing = P.defect_passage_time()
    for settings in (SolverSettings(duration=0.03, settle=0.005, sample_rate=1e6),
                     SolverSettings(duration=0.03, settle=0.005, sample_rate=1e6, max_step=crossing / 40,
                                    rtol=1e-8, atol_scale=0.1)):
        times, states, stats = integrate(P, settings)
        forces = np.empty((times.size, K.N_ROLLER_FORCES, Z))
        K.observe(times, states, P.to_array(), np.empty_like(states), forces)
        peaks.append(forces[times < 0.018, 1, :].max())
    assert peaks[0] > 2 * 200.0  # the impacts are real: well above the static roller load
    assert peaks[1] == pytest.approx(peaks[0], rel=0.03)


# ------------------------------------------------------------------ the diagnostic signal
@pytest.fixture(scope="module")
def runs():
    out = {"none": simulate(**RUN)}
    for kind in LINE:
        out[kind] = simulate(**RUN, defect=kind, **DEFECT)
    return out


@pytest.mark.parametrize("kind", list(LINE))
def test_envelope_peak_at_the_effective_defect_frequency(runs, kind):
    """The envelope spectrum's peak near the line lies within one bin and 1 % of the effective
    frequency (from the run's own cage and spin speeds), and the healthy bearing, read in the same
    band and signal (``ENVELOPE_SIGNAL``), has at most a weak line there (``CONTRAST``)."""
    signal = ENVELOPE_SIGNAL[kind]
    ds = add_envelope(runs[kind], signal, roller=1 if kind == "roller" else None)
    line = LINE[kind]
    f_eff = float(ds.line_frequency_effective.sel(line=line))
    peak = float(ds.envelope_peak_frequency.sel(line=line, harmonic=1))
    resolution = 1.0 / (RUN["duration"] - RUN["settle"])
    assert abs(peak - f_eff) <= resolution and abs(peak - f_eff) <= 0.01 * f_eff
    band = (float(ds.envelope_band_low), float(ds.envelope_band_high))
    healthy = add_envelope(runs["none"], signal, band=band, roller=1 if kind == "roller" else None)
    amp = float(ds.envelope_amplitude.sel(line=line, harmonic=1))
    assert amp > CONTRAST[kind] * float(healthy.envelope_amplitude.sel(line=line, harmonic=1))
    # impulsive somewhere on the rings: the largest kurtosis of the four signals over twice the healthy
    # bearing's (a Gaussian signal has 3); one signal alone moves between hosts (ax_o of the roller
    # defect: 6.5 on one, above 8.2 on the round-2 host)
    assert float(ds.kurtosis.max()) > 2 * float(runs["none"].kurtosis.max())


def test_inner_defect_shows_shaft_sidebands(runs):
    """Under a static load the inner-race defect turns in and out of the load zone once per shaft
    revolution: its envelope line at BPFI carries sidebands at +- f_s (Randall & Antoni 2011)."""
    ds = add_envelope(runs["inner"], "ax_o")
    band = (float(ds.envelope_band_low), float(ds.envelope_band_high))
    healthy = add_envelope(runs["none"], "ax_o", band=band)
    side = ds.sideband_amplitude.sel(line="bpfi", harmonic=1).values
    side_healthy = healthy.sideband_amplitude.sel(line="bpfi", harmonic=1).values
    line = float(ds.envelope_amplitude.sel(line="bpfi", harmonic=1))
    assert np.all(side > 0.2 * line)
    assert np.all(side > 20 * side_healthy)
