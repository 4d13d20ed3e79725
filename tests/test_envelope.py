"""Characteristic frequencies (Harris) and envelope analysis on synthetic bearing-fault signals."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from bearstudy import envelope as E
from bearstudy.params import ParameterError, Params

FS = 20_000.0  # Hz
T = 1.0  # s: frequency resolution 1 Hz


def bursts(f_defect: float, *, fs: float = FS, duration: float = T, f_res: float = 4000.0,
           zeta: float = 0.1, amplitude: float = 1.0, modulation: tuple[float, float] | None = None,
           jitter: float = 0.005, noise: float = 0.2, tone: float = 1.0, seed: int = 0) -> np.ndarray:
    """Decaying resonance bursts exp(-zeta w t) sin(w_d t), one every 1/f_defect, each shifted at
    random by ``jitter`` periods (standard deviation; not cumulative, so the mean rate stays
    f_defect; real impacts jitter with slip, Randall & Antoni 2011), times exact (not rounded to
    samples), optionally amplitude-modulated 1 + m cos(2 pi f_m t) (m, f_m), plus white noise and a
    strong 50 Hz tone (shaft unbalance; not impulsive)."""
    rng = np.random.default_rng(seed)
    n = int(round(fs * duration))
    t = np.arange(n) / fs
    x = noise * rng.standard_normal(n) + tone * np.sin(2 * np.pi * 50.0 * t)
    if f_defect > 0:
        w = 2 * np.pi * f_res
        wd = w * math.sqrt(1 - zeta**2)
        span = int(10 / (zeta * w) * fs) + 1  # 10 decay times
        nominal = np.arange(1e-3, duration, 1.0 / f_defect)
        for tk in nominal + jitter / f_defect * rng.standard_normal(nominal.size):
            a = amplitude
            if modulation is not None:
                a *= 1.0 + modulation[0] * math.cos(2 * np.pi * modulation[1] * tk)
            i0 = int(math.ceil(tk * fs))
            tau = t[i0:i0 + span] - tk
            x[i0:i0 + span] += a * np.exp(-zeta * w * tau) * np.sin(wd * tau)
    return x


# ------------------------------------------------------------------- characteristic frequencies
def test_kinematic_frequencies_of_the_n205_by_hand():
    # Harris & Kotzalas, contact angle 0; N205: D = 2 r_r = 6.78 mm, d_m = 2 r_m = 38.2 mm, Z = 13,
    # f_s = 3000/60 = 50 Hz.  By hand: D/d_m = 6.78/38.2 = 0.177487
    #   FTF  = 50/2 (1 - 0.177487)              = 20.5628 Hz
    #   BPFO = 13 x 20.5628                     = 267.317 Hz
    #   BPFI = 13 (50 - 20.5628)                = 382.683 Hz
    #   BSF  = 38.2/(2 x 6.78) 50 (1 - 0.177487^2) = 2.817109 x 50 x 0.968498 = 136.418 Hz
    kin, eff = E.characteristic_frequencies(3.39e-3, 19.10e-3, 13, 3000.0)
    hand = {"shaft": 50.0, "ftf": 20.5628, "bpfo": 267.317, "bpfi": 382.683, "bsf": 136.418,
            "2bsf": 272.836}
    for k, v in hand.items():
        assert kin[k] == pytest.approx(v, rel=5e-6), k  # 6 significant digits
    assert eff == kin  # no measured speeds: effective = kinematic


def test_harris_equals_the_papers_eqs_31_and_33():
    # Eq 33: cage speed pi n/60 (r_m - r_r)/r_m; Eq 31: spin pi n/60 r_i r_o/(r_r r_m) (params.py)
    p = Params()
    kin, _ = E.characteristic_frequencies(p.r_r, p.r_m, p.Z, p.speed)
    assert kin["ftf"] == pytest.approx(p.cage_pure / (2 * np.pi), rel=1e-12)
    assert kin["bsf"] == pytest.approx(p.spin_pure / (2 * np.pi), rel=1e-6)  # r_i, r_o rounded to 10 um


@settings(max_examples=60, deadline=None)
@given(r_r=st.floats(1e-4, 0.05), ratio=st.floats(1.2, 20.0), Z=st.integers(3, 60),
       speed=st.floats(1.0, 5e4))
def test_kinematic_identities(r_r, ratio, Z, speed):
    r_m = ratio * r_r
    kin, _ = E.characteristic_frequencies(r_r, r_m, Z, speed)
    f_s = speed / 60
    assert kin["bpfo"] + kin["bpfi"] == pytest.approx(Z * f_s, rel=1e-12)
    r_i, r_o = r_m - r_r, r_m + r_r  # Eq 31 written with the race radii
    assert kin["bsf"] == pytest.approx(f_s / 2 * r_i * r_o / (r_r * r_m), rel=1e-12)
    assert kin["ftf"] == pytest.approx(f_s / 2 * (r_m - r_r) / r_m, rel=1e-12)  # Eq 33


def test_effective_frequencies_pure_rolling_and_slip():
    p = Params()
    kin, eff = E.characteristic_frequencies(p.r_r, p.r_m, p.Z, p.speed, cage_speed=p.cage_pure,
                                            spin_speed=p.spin_pure)
    for k in E.LINES:
        assert eff[k] == pytest.approx(kin[k], rel=1e-6), k
    _, slow = E.characteristic_frequencies(p.r_r, p.r_m, p.Z, p.speed, cage_speed=0.98 * p.cage_pure,
                                           spin_speed=0.97 * p.spin_pure)
    assert slow["ftf"] == pytest.approx(0.98 * kin["ftf"], rel=1e-9)
    assert slow["bpfo"] == pytest.approx(0.98 * kin["bpfo"], rel=1e-9)
    # the inner race passes the slower cage faster: BPFI grows by Z x 2 % x FTF
    assert slow["bpfi"] == pytest.approx(kin["bpfi"] + 0.02 * p.Z * kin["ftf"], rel=1e-9)
    assert slow["bsf"] == pytest.approx(0.97 * kin["bsf"], rel=1e-6)
    assert slow["2bsf"] == pytest.approx(2 * slow["bsf"], rel=1e-12)


@pytest.mark.parametrize("kw, field", [({"r_r": -1e-3}, "r_r"), ({"r_r": 0.03}, "r_r"),
                                       ({"Z": 2.5}, "Z"), ({"speed": -10}, "speed")])
def test_bad_geometry_names_the_field(kw, field):
    args = {"r_r": 3.39e-3, "r_m": 19.1e-3, "Z": 13, "speed": 3000.0, **kw}
    with pytest.raises(ParameterError, match=rf"^{field} = .* is invalid: allowed"):
        E.characteristic_frequencies(**args)


# ------------------------------------------------------------------- spectral kurtosis
def test_spectral_kurtosis_of_noise_and_tone():
    rng = np.random.default_rng(1)
    f, sk = E.spectral_kurtosis(rng.standard_normal(200_000), FS, 64)
    assert abs(np.median(sk[2:-2])) < 0.05  # Gaussian: 0
    t = np.arange(200_000) / FS
    f, sk = E.spectral_kurtosis(np.cos(2 * np.pi * 10 * FS / 64 * t), FS, 64)
    assert sk[10] == pytest.approx(-1.0, abs=1e-6)  # a pure tone: -1


@pytest.mark.parametrize("f_res", [3000.0, 4500.0, 7000.0])
def test_sk_band_contains_the_resonance(f_res):
    x = bursts(137.0, f_res=f_res, tone=5.0)
    band = E.select_band(x, FS, min_bandwidth=1000.0)
    assert band.low < f_res < band.high
    assert band.high - band.low >= 1000.0
    assert band.sk > 1.0 and band.method == "spectral kurtosis"


# ------------------------------------------------------------------- envelope spectrum
def test_envelope_amplitude_is_calibrated():
    # (1 + a cos 2 pi f_m t) cos 2 pi f_c t has the envelope 1 + a cos 2 pi f_m t: a at f_m
    t = np.arange(int(FS * T)) / FS
    a, f_m = 0.3, 123.0
    x = (1 + a * np.cos(2 * np.pi * f_m * t)) * np.cos(2 * np.pi * 4000.0 * t)
    spec = E.envelope_spectrum(x, FS, (3000.0, 5000.0))
    amp, freq = E.peak_near(spec, f_m, E.half_width(spec, f_m))
    assert amp == pytest.approx(a, rel=0.01)
    assert freq == pytest.approx(f_m, abs=0.5 * spec.resolution)
    assert spec.band.method == "given"


@pytest.mark.parametrize("f_d", [97.3, 136.4, 267.3, 382.7])
def test_burst_train_gives_its_line_and_noise_does_not(f_d):
    spec = E.envelope_spectrum(bursts(f_d, noise=0.1), FS, (3000.0, 5000.0))
    got = E.line_amplitudes(spec, {"d": f_d}, harmonics=3)
    peak = got["peak_frequency"][0]
    bin_ = spec.resolution
    assert np.all(np.abs(peak - f_d * np.arange(1, 4)) <= min(bin_, 0.01 * f_d) * np.arange(1, 4))
    healthy = E.line_amplitudes(E.envelope_spectrum(bursts(0.0, noise=0.1), FS, (3000.0, 5000.0)),
                                {"d": f_d})
    assert np.all(healthy["amplitude"][0] < 0.1 * got["amplitude"][0])


def test_automatic_band_finds_the_line_too():
    f_d = 267.3
    spec = E.envelope_spectrum(bursts(f_d, f_res=6000.0, tone=5.0), FS, min_bandwidth=1000.0)
    assert spec.band.low < 6000.0 < spec.band.high
    amp, freq = E.peak_near(spec, f_d, E.half_width(spec, f_d))
    assert abs(freq - f_d) <= spec.resolution
    assert amp == pytest.approx(spec.amplitude[(spec.frequency > 20) & (spec.frequency < 1000)].max())


def test_load_zone_modulation_gives_shaft_sidebands():
    f_d, f_s, m = 382.7, 50.0, 0.8  # BPFI, modulated once per shaft turn
    mod = E.line_amplitudes(E.envelope_spectrum(bursts(f_d, modulation=(m, f_s)), FS, (3000.0, 5000.0)),
                            {"bpfi": f_d}, sideband=f_s)
    flat = E.line_amplitudes(E.envelope_spectrum(bursts(f_d), FS, (3000.0, 5000.0)),
                             {"bpfi": f_d}, sideband=f_s)
    line = mod["amplitude"][0, 0]
    lower, upper = mod["sideband_amplitude"][0, 0]
    # AM of depth m puts m/2 of the line into each sideband
    assert 0.25 * m < lower / line < 0.75 * m and 0.25 * m < upper / line < 0.75 * m
    assert np.all(flat["sideband_amplitude"][0, 0] < 0.05 * flat["amplitude"][0, 0])


@pytest.mark.parametrize("band, match", [((5000.0, 12000.0), "band"), ((4000.0, 3000.0), "band"),
                                         ("wide", "band")])
def test_bad_band_names_the_field(band, match):
    with pytest.raises(ParameterError, match=rf"^{match} = .* is invalid: allowed"):
        E.envelope_spectrum(bursts(100.0), FS, band)


def test_impossible_min_bandwidth_is_refused():
    with pytest.raises(ParameterError, match=r"^min_bandwidth = .* is invalid"):
        E.select_band(bursts(100.0), FS, min_bandwidth=9000.0)


# ------------------------------------------------------------------- datasets
def fake_run(line: str = "bpfo", cage_factor: float = 0.98, spin_factor: float = 0.97,
             duration: float = T, **kw) -> xr.Dataset:
    """A bearstudy-like Dataset: attrs, slipping cage and spin speeds, and ax_o = bursts at the
    effective frequency of ``line``."""
    p = Params()
    n = int(round(FS * duration))
    t = 0.1 + np.arange(n) / FS
    _, eff = E.characteristic_frequencies(p.r_r, p.r_m, p.Z, p.speed, cage_speed=cage_factor * p.cage_pure,
                                          spin_speed=spin_factor * p.spin_pure)
    rng = np.random.default_rng(3)
    cage = cage_factor * p.cage_pure * (1 + 1e-3 * rng.standard_normal(n))
    spin = spin_factor * p.spin_pure * (1 + 1e-3 * rng.standard_normal((n, p.Z)))
    ds = xr.Dataset(
        {"ax_o": ("time", bursts(eff[line], duration=duration, **kw),
                  {"units": "m s-2", "long_name": "outer ring and pedestal acceleration x"}),
         "cage_speed": ("time", cage, {"units": "rad s-1"}),
         "spin_speed": (("time", "roller"), spin, {"units": "rad s-1"})},
        coords={"time": ("time", t, {"units": "s"}), "roller": np.arange(1, p.Z + 1)})
    ds.attrs.update({f"param_{k}": v for k, v in p.to_dict().items() if k in
                     ("speed", "r_r", "r_m", "r_i", "r_o", "Z")})
    return ds


@pytest.mark.parametrize("line", ["bpfo", "bpfi", "2bsf"])
def test_add_envelope_finds_the_effective_line(line):
    ds = E.add_envelope(fake_run(line), "ax_o", (3000.0, 5000.0))
    sel = ds.sel(line=line, harmonic=1)
    f_eff = float(sel.line_frequency_effective)
    assert abs(float(sel.envelope_peak_frequency) - f_eff) <= min(1.0 / T, 0.01 * f_eff)
    assert abs(float(sel.peak_deviation_effective)) <= 100.0 / (f_eff * T)
    # the run is slipping: the kinematic line is off by the slip
    assert float(sel.line_frequency_kinematic) != pytest.approx(f_eff, rel=5e-3)
    # the defect's line is the strongest fundamental (2bsf and bpfo lie 1.5 % apart: their windows differ)
    fund = ds.envelope_amplitude.sel(harmonic=1)
    assert fund.idxmax("line").item() == line
    assert ds.ax_o.equals(fake_run(line).ax_o)  # the input is kept


def test_dataset_variables_are_described_and_sized():
    res = E.envelope_analysis(fake_run("bpfi"), harmonics=2, spectrum_max=1500.0)
    for name, var in {**res.data_vars, **res.coords}.items():
        assert "long_name" in var.attrs, name
        if var.dtype.kind == "f" or name == "harmonic":
            assert "units" in var.attrs, name
    assert list(res.line.values) == list(E.LINES)
    assert res.sizes["harmonic"] == 2 and res.sideband_amplitude.sizes["sideband"] == 2
    assert float(res.envelope_frequency.max()) <= 1500.0
    assert res.attrs["envelope_band_method"] == "spectral kurtosis"
    assert float(res.envelope_band_low) < 4000.0 < float(res.envelope_band_high)
    # the sidebands of an unmodulated BPFI are small
    s = res.sideband_amplitude.sel(line="bpfi", harmonic=1)
    assert float(s.max()) < 0.1 * float(res.envelope_amplitude.sel(line="bpfi", harmonic=1))


def test_dataset_errors_name_the_field():
    ds = fake_run(duration=0.2)
    with pytest.raises(ParameterError, match=r"^signal = 'ax_x' is invalid: allowed are the time series ax"):
        E.envelope_analysis(ds, "ax_x")
    with pytest.raises(ParameterError, match=r"^signal = 'spin_speed' is invalid"):
        E.envelope_analysis(ds, "spin_speed")
    bad = ds.assign_coords(time=ds.time.values ** 1.1)
    with pytest.raises(ParameterError, match=r"^time of ax_o is invalid: allowed is uniform"):
        E.envelope_analysis(bad)
    with pytest.raises(ParameterError, match=r"^start = .* is invalid"):
        E.envelope_analysis(ds, start=10.0)
    with pytest.raises(ParameterError, match=r"^harmonics = 0 is invalid"):
        E.envelope_analysis(ds, harmonics=0)
    with pytest.raises(ParameterError, match=r"^dataset attrs param_r_r"):
        E.envelope_analysis(ds.drop_attrs())


def test_roller_picks_that_rollers_spin():
    ds = fake_run(duration=0.2)
    ds["spin_speed"][:, 4] *= 0.9  # roller 5 slips 10 % more
    _, all_ = E.dataset_frequencies(ds)
    _, five = E.dataset_frequencies(ds, roller=5)
    _, one = E.dataset_frequencies(ds, roller=1)
    assert five["bsf"] == pytest.approx(0.9 * one["bsf"], rel=1e-3)
    assert one["bsf"] > all_["bsf"] > five["bsf"] and five["bpfo"] == all_["bpfo"]
    with pytest.raises(ParameterError, match=r"^roller = 14 is invalid: allowed is an integer 1 ... 13"):
        E.dataset_frequencies(ds, roller=14)


def test_start_trims_the_window_and_the_speeds():
    ds = fake_run(duration=0.5)
    late = ds.time.values >= 0.35
    ds["cage_speed"][~late] *= 0.5  # a start-up transient that ``start`` must leave out
    res = E.envelope_analysis(ds, band=(3000.0, 5000.0), start=0.35)
    assert res.attrs["envelope_resolution"] == pytest.approx(1 / 0.25, rel=1e-3)
    assert res.attrs["envelope_start"] == 0.35
    f_late = float(ds.cage_speed[late].mean()) / (2 * np.pi)
    assert float(res.line_frequency_effective.sel(line="ftf")) == pytest.approx(f_late, rel=1e-12)


# ------------------------------------------------------------------- figure
def test_envelope_figure_marks_the_lines():
    from bearstudy.plots_envelope import plot_envelope_spectrum

    ds = E.add_envelope(fake_run("bpfo"), band=(3000.0, 5000.0))
    fig = plot_envelope_spectrum(ds, ["bpfo", "bpfi"])
    ax = fig.axes[0]
    styles = [(ln.get_xdata()[0], ln.get_linestyle()) for ln in ax.get_lines()
              if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]]
    kin = ds.line_frequency_kinematic.sel(line="bpfo").item()
    eff = ds.line_frequency_effective.sel(line="bpfo").item()
    assert (pytest.approx(kin), "--") in styles and (pytest.approx(3 * eff), "-") in styles
    assert len(styles) == 2 * 2 * 3  # 2 lines x (kinematic, effective) x 3 harmonics
    fig.savefig(io.BytesIO(), format="png")
    with pytest.raises(ValueError, match="add_envelope"):
        plot_envelope_spectrum(fake_run())


def test_envelope_text_lists_every_line():
    ds = E.add_envelope(fake_run("bpfo"), band=(3000.0, 5000.0))
    text = E.envelope_text(ds)
    assert text.startswith("envelope of ax_o: band 3000 ... 5000 Hz (given)")
    rows = {ln.split()[0]: ln.split() for ln in text.splitlines()[2:]}
    assert list(rows) == list(E.LINES)
    f_eff = float(ds.line_frequency_effective.sel(line="bpfo"))
    assert float(rows["bpfo"][2]) == pytest.approx(f_eff, rel=1e-3)
    assert E.envelope_text(fake_run()) == ""
