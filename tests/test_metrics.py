"""The Sect 4.1 metrics, by their properties (hypothesis) and on signals with known values."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from bearstudy import metrics as M

signals = hnp.arrays(np.float64, st.integers(2, 300), elements=st.floats(-1e6, 1e6, allow_subnormal=False))


@given(signals)
@settings(max_examples=300, deadline=None)
def test_ptp_rms_rm_properties(x):
    assert M.ptp(x) >= 0
    assert M.rms(x) >= M.rectified_mean(x) * (1 - 1e-12)  # Cauchy-Schwarz
    assert M.rectified_mean(x) <= np.max(np.abs(x)) * (1 + 1e-12)
    assert M.ptp(x) == pytest.approx(M.ptp(x + 123.0), rel=1e-9, abs=1e-6)  # offset-free


@given(signals, st.floats(1e-3, 1e3))
@settings(max_examples=200, deadline=None)
def test_metrics_scale_with_the_signal_and_kurtosis_does_not(x, c):
    assume(np.all((x == 0) | (np.abs(x) > 1e-250)))  # c * x stays a normal float
    assert M.rms(c * x) == pytest.approx(c * M.rms(x), rel=1e-9, abs=1e-300)
    assert M.ptp(c * x) == pytest.approx(c * M.ptp(x), rel=1e-9)
    if np.std(x) > 1e-3 * (np.max(np.abs(x)) + 1e-300):
        assert M.kurtosis(c * x) == pytest.approx(M.kurtosis(x), rel=1e-6)
        assert M.kurtosis(x) >= 1.0 - 1e-9  # Pearson kurtosis >= 1 for any distribution


def test_tiny_signals_do_not_underflow():
    x = np.array([1e-200, -1e-200, 1e-200])
    assert M.rms(x) == pytest.approx(1e-200)
    assert M.kurtosis(np.array([1.7e-92, 0.0])) == pytest.approx(1.0)  # found by hypothesis


def test_kurtosis_of_sine_and_noise():
    t = np.arange(100000) / 100000
    assert M.kurtosis(np.sin(2 * np.pi * 50 * t)) == pytest.approx(1.5, abs=1e-3)
    noise = np.random.default_rng(0).normal(size=200000)
    assert M.kurtosis(noise) == pytest.approx(3.0, abs=0.05)


def test_known_values_of_a_sine():
    t = np.arange(100000) / 100000
    x = 2.0 * np.sin(2 * np.pi * 50 * t)
    assert M.ptp(x) == pytest.approx(4.0, rel=1e-6)
    assert M.rms(x) == pytest.approx(2 / np.sqrt(2), rel=1e-6)
    assert M.rectified_mean(x) == pytest.approx(4 / np.pi, rel=1e-6)


def test_slip_rate_eq30():
    assert M.slip_rate(100.0, np.array([100.0, 90.0, 110.0])).tolist() == pytest.approx([0, 10, -10])


@given(hnp.arrays(np.float64, st.tuples(st.integers(1, 4), st.integers(2, 200)),
                  elements=st.floats(-1e6, 1e6, allow_subnormal=False)))
@settings(max_examples=200, deadline=None)
@pytest.mark.filterwarnings("ignore:Precision loss:RuntimeWarning")  # scipy's, on near-constant draws
def test_kurtosis_agrees_with_scipy(x):
    """The NumPy moment ratio (no scipy.stats import in a simulate job) against scipy's, along
    either axis; NaN for a constant signal, as scipy gives."""
    from scipy import stats

    for axis in (0, -1):
        ours = M.kurtosis(x, axis=axis)
        dev = x - x.mean(axis=axis, keepdims=True)
        scale = np.max(np.abs(dev), axis=axis, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            theirs = stats.kurtosis(dev / np.where(scale > 0, scale, 1.0), axis=axis, fisher=False, bias=True)
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-12)
