"""The runner's dataset: layout, units, attributes, and that its numbers are its signals'."""

import numpy as np
import pytest

from bearstudy import Params, simulate

SHORT = dict(duration=0.012, settle=0.002)


@pytest.fixture(scope="module")
def ds():
    return simulate(**SHORT)


def test_dataset_layout_units_and_attrs(ds):
    assert ds.sizes["time"] == 200 and ds.sizes["roller"] == 13
    np.testing.assert_allclose(np.diff(ds.time.values), 1 / 20000)
    assert ds.time.values[0] == pytest.approx(0.002)
    for name in ["x_o", "y_o", "ax_o", "ay_o", "x_i", "y_i", "ax_i", "ay_i", "cage_speed",
                 "spin_speed", "orbit_speed", "displacement", "P_i", "P_o", "ptp", "rms", "rm",
                 "kurtosis", "roller_slip_rate", "cage_slip_rate", "roller_displacement"]:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
        assert np.all(np.isfinite(ds[name].values)), name
    for key in ("param_speed", "param_k_i", "param_friction_sign", "solver_method", "solver_rtol",
                "n_accepted", "n_rejected", "n_rhs", "wall_time", "bearstudy_version", "variant"):
        assert key in ds.attrs, key
    assert ds.attrs["variant"] == "consistent"


def test_accelerations_come_from_the_equations_of_motion(ds):
    """a = dv/dt: the sampled acceleration matches the derivative of the sampled velocity."""
    dt = 1 / 20000
    for ax in ("ax_o", "ay_i"):
        v = ds["v" + ax[1:]].values
        central = (v[2:] - v[:-2]) / (2 * dt)
        a = ds[ax].values[1:-1]
        # the 100 kHz content aliases in a difference at 20 kHz: compare the smooth part
        assert np.corrcoef(central, a)[0, 1] > 0.9


def test_metrics_are_those_of_the_signals(ds):
    a = ds.ax_o.values
    assert float(ds.ptp.sel(signal="ax_o")) == pytest.approx(a.max() - a.min())
    assert float(ds.rms.sel(signal="ax_o")) == pytest.approx(np.sqrt(np.mean(a**2)))
    assert float(ds.rm.sel(signal="ax_o")) == pytest.approx(np.mean(np.abs(a)))


def test_paper_variant_switches_every_item():
    p = Params.from_dict({}, variant="paper")
    assert (p.beta, p.friction_sign, p.outer_contact, p.roller_inertia, p.slip_speed) == (
        "paper", "paper", "paper", "paper", "cage")
    assert p.variant == "paper" and Params().variant == "consistent"
    assert Params(beta="paper").variant == "custom"
