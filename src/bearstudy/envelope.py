"""Characteristic bearing frequencies and envelope analysis (the diagnostic signal of a local defect).

Characteristic frequencies of a cylindrical roller bearing (contact angle 0, outer race fixed, inner
race turning at the shaft frequency f_s), after Harris & Kotzalas, *Rolling Bearing Analysis*
(5th ed., 2006, vol. 1: the kinematic cage and rolling-element speeds, contact angle 0), with roller
diameter D = 2 r_r and pitch diameter d_m = 2 r_m:

* FTF  = f_s/2 (1 - D/d_m)                  cage (fundamental train) frequency
* BPFO = Z FTF                              roller pass frequency on the outer race
* BPFI = Z (f_s - FTF)                      roller pass frequency on the inner race
* BSF  = d_m/(2D) f_s (1 - (D/d_m)^2)       roller spin frequency relative to the cage
* 2BSF                                      a roller defect strikes both races once per spin

The paper's Eq 33 (cage speed pi n/60 (r_m - r_r)/r_m) is the same FTF, since (r_m - r_r)/r_m =
1 - r_r/r_m = 1 - D/d_m, and its Eq 31 (spin pi n/60 r_i r_o/(r_r r_m)) is the same BSF, since
r_i r_o = (r_m - r_r)(r_m + r_r) = r_m^2 (1 - (D/d_m)^2) (tests/test_envelope.py checks both).

*Effective* frequencies replace the kinematic cage and spin speeds by a run's own time-mean cage
speed and roller spin speed (relative to the roller's orbit frame), which carry the slip:
FTF_eff = mean(cage_speed)/2pi, BPFO_eff = Z FTF_eff, BPFI_eff = Z (f_s - FTF_eff),
BSF_eff = mean(spin_speed)/2pi (mean over time and rollers).

Envelope analysis (Randall & Antoni 2011, "Rolling element bearing diagnostics - a tutorial",
MSSP 25(2)): band-pass around a resonance excited by the impacts, Hilbert envelope, spectrum of
the envelope.  Here, all on scipy.signal:

1. Band: given, or the band of largest spectral kurtosis (SK). SK after Antoni 2006, "The spectral
   kurtosis: a useful tool for characterising non-stationary signals", MSSP 20(2) 282-307, in its
   STFT estimate K(f) = <|X(t,f)|^4> / <|X(t,f)|^2>^2 - 2 (0 for Gaussian noise, -1 for a pure
   tone, large for impulsive content), computed with ``scipy.signal.stft`` (Hann window, 75 %
   overlap, no boundary padding) for each window length N_w in ``window_lengths`` (default 16 ...
   1024 samples, powers of two and 1.5 times them) that gives at least ``min_frames`` (256) frames.
   This is a coarse STFT-based kurtogram in the sense of Antoni & Randall 2006, "The spectral
   kurtosis: application to the vibratory surveillance and diagnostics of rotating machines", MSSP
   20(2) 308-331 (not their fast filter-bank kurtogram). The candidate band of bin k is centred on
   f_k = k fs/N_w with the full -6 dB width of the Hann window, 2 fs/N_w (F. J. Harris 1978, Proc.
   IEEE 66(1), table 1), i.e. [f_k - fs/N_w, f_k + fs/N_w]; window lengths whose band is narrower
   than ``min_bandwidth`` are skipped (:func:`envelope_analysis` asks for 3 x the highest
   fundamental line, so that the envelope can hold the lines), as are bins whose band touches 0 or
   the Nyquist frequency (there the STFT of a real signal is not circular and K is biased towards
   +1). The (N_w, k) of largest K wins. Note that a strictly periodic burst train with long ringing
   is nearly deterministic and has a low K; jitter of the impacts (slip) is what makes it impulsive
   in the SK sense (Randall & Antoni 2011).
2. Zero-phase Butterworth band-pass: ``scipy.signal.butter(order, band, 'bandpass', output='sos')``
   and ``sosfiltfilt`` (order 4 by default, applied forward and backward).
3. Envelope |hilbert(x_bp)|, mean removed.
4. Envelope spectrum: ``scipy.signal.periodogram`` with a Hann window, ``detrend='constant'`` and
   ``scaling='spectrum'`` (one-sided; the window's coherent gain is divided out), read as the
   amplitude sqrt(2 P): a sinusoid a cos(2 pi f t) in the envelope reads a at its bin (up to the
   Hann scalloping loss of at most 15 % between bins, which the zero padding ``pad`` reduces).
5. Line amplitude: the largest envelope amplitude within +-w of each harmonic h f of each line,
   with w = max(``bins``/T, ``tolerance`` h f) (T the signal length, so 1/T the frequency
   resolution; defaults 1 bin and 1 %); the frequency of that maximum is the detected peak
   frequency.  Sidebands: the same reading at h f - f_s and h f + f_s (inner-race load-zone
   modulation).  Lines closer together than w cannot be told apart by this reading: for the N205
   at 3000 r/min, BPFO (267.3 Hz) and 2 BSF (272.8 Hz) lie 5.5 Hz apart, so a run needs T >= 0.4 s
   (w = 2.7 Hz each) to keep their windows apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from scipy import fft as sp_fft
from scipy import signal as sps

from .params import ParameterError

#: Characteristic lines in the order of the ``line`` dimension.
LINES: tuple[str, ...] = ("ftf", "bpfo", "bpfi", "bsf", "2bsf")
LINE_NAMES = {"ftf": "cage (fundamental train) frequency FTF",
              "bpfo": "roller pass frequency, outer race (BPFO)",
              "bpfi": "roller pass frequency, inner race (BPFI)",
              "bsf": "roller spin frequency (BSF)",
              "2bsf": "roller defect frequency, both races (2 BSF)"}
#: STFT window lengths of the SK band search: powers of two and 1.5 times them (as the 1/3 levels
#: of the fast kurtogram interleave the binary ones)
DEFAULT_WINDOW_LENGTHS: tuple[int, ...] = (16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512, 768, 1024)
Frequencies = tuple[dict[str, float], dict[str, float]]  # (kinematic, effective), name -> Hz


def _positive(name: str, value: Any, unit: str = "") -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{name} = {value!r}{' ' + unit if unit else ''} is invalid: "
                             "allowed is a finite number > 0")
    return v


# ---------------------------------------------------------------------- characteristic frequencies
def characteristic_frequencies(r_r: float, r_m: float, Z: int, speed: float, *,
                               cage_speed: float | None = None,
                               spin_speed: float | None = None) -> Frequencies:
    """Kinematic and effective characteristic frequencies [Hz] of a cylindrical roller bearing.

    ``r_r`` roller radius and ``r_m`` pitch radius [m], ``Z`` rollers, ``speed`` shaft speed
    [r/min]; optionally the measured mean ``cage_speed`` and roller ``spin_speed`` (relative to
    the orbit frame) [rad/s].  Returns ``(kinematic, effective)``, each with the keys ``shaft``
    and :data:`LINES`; an effective frequency whose speed is not given equals the kinematic one.
    """
    r_r, r_m = _positive("r_r", r_r, "m"), _positive("r_m", r_m, "m")
    if r_r >= r_m:
        raise ParameterError(f"r_r = {r_r:g} m is invalid: allowed is 0 < r_r < r_m = {r_m:g} m")
    if int(Z) != Z or Z < 1:
        raise ParameterError(f"Z = {Z!r} is invalid: allowed is an integer >= 1")
    speed = float(speed)
    if not (math.isfinite(speed) and speed >= 0):
        raise ParameterError(f"speed = {speed!r} r/min is invalid: allowed is a finite number >= 0")
    Z = int(Z)
    f_s = speed / 60.0
    D, d_m = 2.0 * r_r, 2.0 * r_m
    ftf = 0.5 * f_s * (1.0 - D / d_m)  # Harris & Kotzalas; = Eq 33 / 2pi
    bsf = d_m / (2.0 * D) * f_s * (1.0 - (D / d_m) ** 2)  # Harris & Kotzalas; = Eq 31 / 2pi
    kin = _lines(Z, f_s, ftf, bsf)
    ftf_eff = ftf if cage_speed is None else float(cage_speed) / (2.0 * math.pi)
    bsf_eff = bsf if spin_speed is None else float(spin_speed) / (2.0 * math.pi)
    return kin, _lines(Z, f_s, ftf_eff, bsf_eff)


def _lines(Z: int, f_s: float, ftf: float, bsf: float) -> dict[str, float]:
    return {"shaft": f_s, "ftf": ftf, "bpfo": Z * ftf, "bpfi": Z * (f_s - ftf), "bsf": bsf,
            "2bsf": 2.0 * bsf}


def dataset_frequencies(ds: xr.Dataset, start: float | None = None, roller: int | None = None) -> Frequencies:
    """:func:`characteristic_frequencies` of a bearstudy run: geometry and speed from the
    ``param_*`` attrs, effective values from the time mean of ``cage_speed`` and of ``spin_speed``
    from ``start`` [s] on, over all rollers or over the one numbered ``roller`` (1 ... Z: the
    defective roller, whose own spin sets its defect frequency)."""
    missing = [k for k in ("param_r_r", "param_r_m", "param_Z", "param_speed") if k not in ds.attrs]
    if missing:
        raise ParameterError(f"dataset attrs {', '.join(missing)} are missing: a bearstudy run has them")
    if start is not None:
        ds = ds.sel(time=slice(start, None))
    cage = float(ds["cage_speed"].mean()) if "cage_speed" in ds else None
    spin = None
    if "spin_speed" in ds:
        sp = ds["spin_speed"]
        if roller is not None:
            numbers = [int(r) for r in ds["roller"].values]
            if roller not in numbers:
                raise ParameterError(f"roller = {roller!r} is invalid: allowed is an integer "
                                     f"{min(numbers)} ... {max(numbers)}")
            sp = sp.sel(roller=roller)
        spin = float(sp.mean())
    a = ds.attrs
    return characteristic_frequencies(a["param_r_r"], a["param_r_m"], a["param_Z"], a["param_speed"],
                                      cage_speed=cage, spin_speed=spin)


# ---------------------------------------------------------------------- spectral kurtosis
def spectral_kurtosis(x: np.ndarray, fs: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """STFT estimate of the spectral kurtosis (Antoni 2006): frequencies [Hz] and K(f) [1]."""
    f, _, X = sps.stft(np.asarray(x, dtype=float), fs=fs, window="hann", nperseg=nperseg,
                       noverlap=3 * nperseg // 4, boundary=None, padded=False, detrend=False)
    p2 = np.abs(X) ** 2
    m2 = p2.mean(axis=-1)
    m4 = (p2 ** 2).mean(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sk = np.where(m2 > 0, m4 / np.where(m2 > 0, m2, 1.0) ** 2 - 2.0, np.nan)
    return f, sk


@dataclass(frozen=True)
class Band:
    """A band-pass band [Hz]; ``sk`` and ``nperseg`` say how spectral kurtosis chose it (NaN and 0
    when the band was given)."""

    low: float
    high: float
    sk: float = math.nan
    nperseg: int = 0

    @property
    def method(self) -> str:
        return "given" if self.nperseg == 0 else "spectral kurtosis"


def select_band(x: np.ndarray, fs: float, *, window_lengths: tuple[int, ...] = DEFAULT_WINDOW_LENGTHS,
                min_bandwidth: float = 0.0, min_frames: int = 256) -> Band:
    """The band of largest spectral kurtosis over the STFT window lengths (module docstring),
    among bands at least ``min_bandwidth`` [Hz] wide and window lengths that give at least
    ``min_frames`` STFT frames (the SK estimate of stationary noise scatters more, the fewer the
    frames, and the largest of many scattered values would otherwise win)."""
    fs = _positive("fs", fs, "Hz")
    x = np.asarray(x, dtype=float)
    best: Band | None = None
    for nw in sorted({int(n) for n in window_lengths}):
        frames = 1 + (x.size - nw) // (nw - 3 * nw // 4) if x.size >= nw else 0
        half = fs / nw
        if nw < 8 or frames < min_frames or 2 * half < min_bandwidth:
            continue
        f, sk = spectral_kurtosis(x, fs, nw)
        inside = (f - half > 0) & (f + half < fs / 2)
        if not inside.any() or not np.isfinite(sk[inside]).any():
            continue
        k = np.flatnonzero(inside)[np.nanargmax(sk[inside])]
        if best is None or sk[k] > best.sk:
            best = Band(float(f[k] - half), float(f[k] + half), float(sk[k]), nw)
    if best is None:
        raise ParameterError(
            f"min_bandwidth = {min_bandwidth:g} Hz is invalid for this signal: no STFT window length in "
            f"{tuple(window_lengths)} gives a band that wide inside (0, fs/2 = {fs / 2:g} Hz) with at "
            f"least {min_frames} frames; allowed is a smaller min_bandwidth, shorter windows or a longer "
            "signal")
    return best


def _check_band(band: Any, fs: float) -> Band:
    if isinstance(band, Band):
        lo, hi = band.low, band.high
    else:
        try:
            lo, hi = (float(v) for v in band)
        except (TypeError, ValueError):
            raise ParameterError(f"band = {band!r} is invalid: allowed is a pair (f_lo, f_hi) in Hz "
                                 "or None (chosen by spectral kurtosis)") from None
        band = Band(lo, hi)
    if not (0 < lo < hi < fs / 2):
        raise ParameterError(f"band = ({lo:g}, {hi:g}) Hz is invalid: allowed is 0 < f_lo < f_hi < "
                             f"fs/2 = {fs / 2:g} Hz")
    return band


# ---------------------------------------------------------------------- envelope
def envelope(x: np.ndarray, fs: float, band: Band | tuple[float, float], order: int = 4) -> np.ndarray:
    """Hilbert envelope of ``x`` after a zero-phase Butterworth band-pass, mean removed."""
    fs = _positive("fs", fs, "Hz")
    band = _check_band(band, fs)
    if int(order) != order or not 1 <= order <= 12:
        raise ParameterError(f"order = {order!r} is invalid: allowed is an integer 1 ... 12")
    sos = sps.butter(int(order), [band.low, band.high], btype="bandpass", output="sos", fs=fs)
    xb = sps.sosfiltfilt(sos, np.asarray(x, dtype=float))
    n = xb.size
    env = np.abs(sps.hilbert(xb, N=sp_fft.next_fast_len(n, real=True))[:n])
    return env - env.mean()


@dataclass(frozen=True)
class EnvelopeSpectrum:
    """One-sided envelope amplitude spectrum (``amplitude`` in the signal's units at ``frequency``
    [Hz]), the band used and the frequency resolution 1/T [Hz] of the signal."""

    frequency: np.ndarray
    amplitude: np.ndarray
    band: Band
    resolution: float


def envelope_spectrum(x: np.ndarray, fs: float, band: Band | tuple[float, float] | None = None, *,
                      order: int = 4, pad: int = 4, window_lengths: tuple[int, ...] = DEFAULT_WINDOW_LENGTHS,
                      min_bandwidth: float = 0.0, min_frames: int = 256) -> EnvelopeSpectrum:
    """Envelope spectrum of ``x`` sampled at ``fs`` [Hz]; ``band`` None chooses it by spectral
    kurtosis (:func:`select_band`); ``pad`` zero-pads the envelope to ``pad`` times its length."""
    fs = _positive("fs", fs, "Hz")
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 64 or not np.isfinite(x).all():
        raise ParameterError(f"signal of shape {x.shape} is invalid: allowed is one finite series of "
                             "at least 64 samples")
    if int(pad) != pad or not 1 <= pad <= 64:
        raise ParameterError(f"pad = {pad!r} is invalid: allowed is an integer 1 ... 64")
    band = select_band(x, fs, window_lengths=window_lengths, min_bandwidth=min_bandwidth,
                       min_frames=min_frames) if band is None else _check_band(band, fs)
    env = envelope(x, fs, band, order)
    nfft = sp_fft.next_fast_len(int(pad) * env.size, real=True)
    f, p = sps.periodogram(env, fs=fs, window="hann", nfft=nfft, detrend="constant",
                           scaling="spectrum")
    return EnvelopeSpectrum(f, np.sqrt(2.0 * p), band, fs / x.size)


def _check_reading(harmonics: int, tolerance: float, bins: float) -> None:
    if int(harmonics) != harmonics or not 1 <= harmonics <= 20:
        raise ParameterError(f"harmonics = {harmonics!r} is invalid: allowed is an integer 1 ... 20")
    if not (math.isfinite(tolerance) and 0 <= tolerance < 0.5):
        raise ParameterError(f"tolerance = {tolerance!r} is invalid: allowed is 0 <= tolerance < 0.5")
    if not (math.isfinite(bins) and bins >= 0):
        raise ParameterError(f"bins = {bins!r} is invalid: allowed is a finite number >= 0")


def half_width(spec: EnvelopeSpectrum, f: float, tolerance: float = 0.01, bins: float = 1.0) -> float:
    """Half-width [Hz] of the reading window at ``f``: max(bins/T, tolerance f)."""
    return max(bins * spec.resolution, tolerance * abs(f))


def peak_near(spec: EnvelopeSpectrum, f: float, w: float) -> tuple[float, float]:
    """(amplitude, frequency) of the largest envelope amplitude within ``f`` +- ``w`` [Hz]; NaN, NaN
    when that window leaves the spectrum's range (0, fs/2]."""
    fr = spec.frequency
    if not (np.isfinite(f) and f - w > 0 and f + w <= fr[-1]):
        return math.nan, math.nan
    i0, i1 = np.searchsorted(fr, [f - w, f + w], side="left")
    i1 = max(i1, i0 + 1)
    k = i0 + int(np.argmax(spec.amplitude[i0:i1]))
    return float(spec.amplitude[k]), float(fr[k])


def line_amplitudes(spec: EnvelopeSpectrum, lines: dict[str, float], *, harmonics: int = 3,
                    tolerance: float = 0.01, bins: float = 1.0,
                    sideband: float | None = None) -> dict[str, np.ndarray]:
    """Envelope amplitude and peak frequency at harmonics 1..``harmonics`` of each line in
    ``lines`` (name -> frequency [Hz]), read within +- :func:`half_width`; with ``sideband`` [Hz]
    (usually f_s) also the amplitudes at h f -+ sideband, read with the line's window.  Arrays:
    ``amplitude``, ``peak_frequency`` (line, harmonic) and ``sideband_amplitude`` (line, harmonic,
    2: lower, upper)."""
    _check_reading(harmonics, tolerance, bins)
    names = list(lines)
    amp = np.full((len(names), harmonics), np.nan)
    peak = np.full_like(amp, np.nan)
    side = np.full((len(names), harmonics, 2), np.nan)
    for i, name in enumerate(names):
        for j in range(harmonics):
            fh = (j + 1) * lines[name]
            w = half_width(spec, fh, tolerance, bins)
            amp[i, j], peak[i, j] = peak_near(spec, fh, w)
            if sideband is not None:
                side[i, j, 0] = peak_near(spec, fh - sideband, w)[0]
                side[i, j, 1] = peak_near(spec, fh + sideband, w)[0]
    return {"amplitude": amp, "peak_frequency": peak, "sideband_amplitude": side}


# ---------------------------------------------------------------------- datasets
def _var(data, dims, units, long_name, **attrs) -> xr.Variable:
    return xr.Variable(dims, data, attrs={"units": units, "long_name": long_name, **attrs})


def _signal_and_rate(ds: xr.Dataset, signal: str, start: float | None) -> tuple[np.ndarray, float]:
    if signal not in ds:
        cands = [k for k, v in ds.data_vars.items() if v.dims == ("time",)]
        raise ParameterError(f"signal = {signal!r} is invalid: allowed are the time series "
                             f"{', '.join(cands) or '(none in this dataset)'}")
    da = ds[signal]
    if da.dims != ("time",):
        raise ParameterError(f"signal = {signal!r} is invalid: it has dims {da.dims}; allowed is a "
                             "series over time alone")
    if start is not None:
        da = da.sel(time=slice(start, None))
    t = np.asarray(da["time"].values, dtype=float)
    if t.size < 64:
        raise ParameterError(f"start = {start!r} s is invalid: it leaves {t.size} samples of "
                             f"{signal}; allowed leaves at least 64")
    dt = np.diff(t)
    mean = dt.mean()
    if not mean > 0 or np.abs(dt - mean).max() > 1e-6 * mean:
        raise ParameterError(f"time of {signal} is invalid: allowed is uniform, increasing sampling "
                             f"(steps {dt.min():g} ... {dt.max():g} s)")
    return np.asarray(da.values, dtype=float), 1.0 / mean


def envelope_analysis(ds: xr.Dataset, signal: str = "ax_o", band: tuple[float, float] | None = None, *,
                      harmonics: int = 3, tolerance: float = 0.01, bins: float = 1.0, order: int = 4,
                      pad: int = 4, start: float | None = None, roller: int | None = None,
                      window_lengths: tuple[int, ...] = DEFAULT_WINDOW_LENGTHS,
                      min_bandwidth: float | None = None, min_frames: int = 256,
                      spectrum_max: float | None = None) -> xr.Dataset:
    """Envelope analysis of one run's ``signal`` (module docstring) as a Dataset of its own.

    ``band`` None chooses the band by spectral kurtosis, among bands at least ``min_bandwidth``
    [Hz] wide (default: 3 x the highest fundamental line, so that the envelope keeps its lines).
    The line amplitudes are read around the *effective* frequencies (BSF from the spin of
    ``roller`` alone when given, see :func:`dataset_frequencies`).  ``spectrum_max`` [Hz]
    (default: (harmonics + 1) x the highest line) caps the stored envelope spectrum.
    """
    x, fs = _signal_and_rate(ds, signal, start)
    kin, eff = dataset_frequencies(ds, start, roller)
    top = max(eff[k] for k in LINES)
    if min_bandwidth is None:
        min_bandwidth = min(3.0 * top, 0.4 * fs)
    spec = envelope_spectrum(x, fs, band, order=order, pad=pad, window_lengths=window_lengths,
                             min_bandwidth=min_bandwidth, min_frames=min_frames)
    read = line_amplitudes(spec, {k: eff[k] for k in LINES}, harmonics=harmonics,
                           tolerance=tolerance, bins=bins, sideband=eff["shaft"])
    h = np.arange(1, harmonics + 1)
    f_kin = np.array([kin[k] for k in LINES])[:, None] * h
    f_eff = np.array([eff[k] for k in LINES])[:, None] * h
    with np.errstate(invalid="ignore", divide="ignore"):
        dev_kin = (read["peak_frequency"] - f_kin) / f_kin * 100.0
        dev_eff = (read["peak_frequency"] - f_eff) / f_eff * 100.0
    fmax = (harmonics + 1) * top if spectrum_max is None else _positive("spectrum_max", spectrum_max, "Hz")
    keep = spec.frequency <= fmax
    LH = ("line", "harmonic")
    su = ds[signal].attrs.get("units", "1")
    sname = ds[signal].attrs.get("long_name", signal)
    data = {
        "line_frequency_kinematic": _var(f_kin[:, 0], ("line",), "Hz",
                                         "characteristic frequency, kinematic (Harris)"),
        "line_frequency_effective": _var(f_eff[:, 0], ("line",), "Hz",
                                         "characteristic frequency, effective (run's mean speeds)"),
        "envelope_amplitude": _var(read["amplitude"], LH, su,
                                   f"envelope amplitude of {signal} at the effective line harmonic"),
        "envelope_peak_frequency": _var(read["peak_frequency"], LH, "Hz",
                                        "frequency of the largest envelope peak near the line harmonic"),
        "peak_deviation_kinematic": _var(dev_kin, LH, "%",
                                         "peak frequency deviation from the kinematic line harmonic"),
        "peak_deviation_effective": _var(dev_eff, LH, "%",
                                         "peak frequency deviation from the effective line harmonic"),
        "sideband_amplitude": _var(read["sideband_amplitude"], LH + ("sideband",), su,
                                   f"envelope amplitude of {signal} at the line harmonic -+ shaft frequency"),
        "shaft_frequency": _var(eff["shaft"], (), "Hz", "shaft frequency f_s"),
        "envelope_band_low": _var(spec.band.low, (), "Hz", "envelope band-pass lower edge"),
        "envelope_band_high": _var(spec.band.high, (), "Hz", "envelope band-pass upper edge"),
        "envelope_band_sk": _var(spec.band.sk, (), "1",
                                 "spectral kurtosis of the chosen band (NaN: band given)"),
        "envelope_spectrum": _var(spec.amplitude[keep], ("envelope_frequency",), su,
                                  f"envelope spectrum amplitude of {signal}"),
    }
    coords = {
        "line": ("line", np.array(LINES, dtype=object),
                 {"long_name": "characteristic line", "description": "; ".join(
                     f"{k}: {v}" for k, v in LINE_NAMES.items())}),
        "harmonic": ("harmonic", h, {"units": "1", "long_name": "harmonic number"}),
        "sideband": ("sideband", np.array(["lower", "upper"], dtype=object),
                     {"long_name": "sideband (line harmonic - f_s, + f_s)"}),
        "envelope_frequency": ("envelope_frequency", spec.frequency[keep],
                               {"units": "Hz", "long_name": "envelope spectrum frequency"}),
    }
    out = xr.Dataset(data, coords=coords)
    out.attrs.update({
        "envelope_signal": signal, "envelope_signal_long_name": sname,
        "envelope_band_method": spec.band.method, "envelope_band_nperseg": spec.band.nperseg,
        "envelope_filter": f"Butterworth band-pass order {int(order)}, zero phase (sosfiltfilt)",
        "envelope_window": "hann (coherent gain corrected), one-sided amplitude",
        "envelope_resolution": spec.resolution, "envelope_pad": int(pad),
        "envelope_tolerance": float(tolerance), "envelope_bins": float(bins),
        "envelope_start": math.nan if start is None else float(start),
        "envelope_roller": 0 if roller is None else int(roller),
    })
    return out


def add_envelope(ds: xr.Dataset, signal: str = "ax_o", band: tuple[float, float] | None = None,
                 **kwargs: Any) -> xr.Dataset:
    """``ds`` with the variables, coordinates and attrs of :func:`envelope_analysis` added."""
    res = envelope_analysis(ds, signal, band, **kwargs)
    out = ds.merge(res, combine_attrs="override")
    out.attrs = {**ds.attrs, **res.attrs}
    return out


def envelope_text(ds: xr.Dataset) -> str:
    """The envelope results of a run as a text table (for ``bearstudy show``): per line the
    kinematic and effective frequency, the detected peak and its deviations, the amplitude at each
    harmonic and the shaft sidebands of the fundamental; '' when ``ds`` holds none."""
    if "envelope_amplitude" not in ds:
        return ""
    import pandas as pd

    amp = ds["envelope_amplitude"]
    units = amp.attrs.get("units", "")
    rows = {}
    for k in ds["line"].values:
        sel = ds.sel(line=k)
        row = {"f_kin": float(sel.line_frequency_kinematic),
               "f_eff": float(sel.line_frequency_effective),
               "peak": float(sel.envelope_peak_frequency.isel(harmonic=0)),
               "dev_kin%": float(sel.peak_deviation_kinematic.isel(harmonic=0)),
               "dev_eff%": float(sel.peak_deviation_effective.isel(harmonic=0))}
        for h in ds["harmonic"].values:
            row[f"A_{int(h)}x"] = float(sel.envelope_amplitude.sel(harmonic=h))
        if "sideband_amplitude" in ds:
            lo, hi = (float(v) for v in sel.sideband_amplitude.isel(harmonic=0).values)
            row["A_1x-fs"], row["A_1x+fs"] = lo, hi
        rows[str(k)] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    head = (f"envelope of {ds.attrs.get('envelope_signal', '?')}: band "
            f"{float(ds.envelope_band_low):.0f} ... {float(ds.envelope_band_high):.0f} Hz "
            f"({ds.attrs.get('envelope_band_method', '?')}"
            + (f", SK {float(ds.envelope_band_sk):.2f}" if np.isfinite(float(ds.envelope_band_sk)) else "")
            + f"), resolution {ds.attrs.get('envelope_resolution', math.nan):.3g} Hz; frequencies "
            f"[Hz], peak deviations [%] at the fundamental, envelope amplitudes A [{units}]")
    return head + "\n" + table.to_string(float_format=lambda v: f"{v:.4g}")
