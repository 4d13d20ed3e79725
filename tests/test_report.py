"""The report's comparison rules, on synthetic datasets whose verdicts are known."""

import numpy as np
import pytest
import xarray as xr

from bearstudy import paper
from bearstudy.report import deviation, relative_range, table_mass, trend_verdict


def grid(f):
    load = np.array([5.0, 10, 20, 50])
    speed = np.array([1000.0, 2000, 3000, 4000])
    values = f(load[:, None], speed[None, :])
    return xr.DataArray(values, coords={"load": load, "speed": speed}, dims=("load", "speed"))


def test_trend_verdicts():
    rising = grid(lambda lo, s: s * (1 + 0.001 * lo))
    assert trend_verdict(rising, "speed", +1)[0] == "holds"
    assert trend_verdict(rising, "speed", -1)[0] == "does not hold"
    assert trend_verdict(rising, "load", 0)[0] == "holds"  # spans 4.5 % of the mean: little
    steep = grid(lambda lo, s: lo**2 + 0 * s)
    assert trend_verdict(steep, "load", 0)[0] == "does not hold"
    assert relative_range(steep, "load") > relative_range(steep, "speed") == 0
    noisy = grid(lambda lo, s: np.sin(7 * s + lo))
    assert trend_verdict(noisy, "speed", +1)[0] in ("does not hold", "holds")
    with_nan = rising.where(rising.speed < 3000)
    assert trend_verdict(with_nan, "speed", +1)[0] == "undetermined"


def test_deviation():
    assert deviation(110.0, 100.0) == "+10.0 % (x1.1)"
    assert deviation(float("nan"), 100.0) == "n/a"


def test_table_mass_decrease():
    m = np.array([5.0, 10.0, 15.0])
    ptp = 600.0 / m
    ds = xr.Dataset(
        {"ptp": (("variant", "m_out", "signal"), ptp[None, :, None]),
         "rms": (("variant", "m_out", "signal"), 0.1 * ptp[None, :, None])},
        coords={"variant": ["consistent"], "m_out": m, "signal": ["ax_o"]})
    df = table_mass(ds, "m_out", "ax_o", paper.TABLE2, paper.TABLE2_DECREASE)
    assert df["PTP, the paper"].tolist()[:3] == [133.6, 66.4, 44.2]
    assert df["PTP, ours consistent"].iloc[-1] == pytest.approx(100 * (1 - 5 / 15))
    assert df["PTP, the paper"].iloc[-1] == 66.9
