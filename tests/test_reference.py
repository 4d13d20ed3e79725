"""The paper and consistent variants compute what they computed before round 2.

``tests/data/reference_runs.npz`` was written by the round-1 code (commit 9dd1bdb) from a 10 ms
run of each variant at the validation case (``make_reference`` below, kept so that it can be
regenerated on purpose).  Every new law (clearance, damping, loads, defects) defaults to off, and
a refactor must not move these numbers: each array agrees to 1e-9 relative to its largest value.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import bearstudy

REFERENCE = Path(__file__).parent / "data" / "reference_runs.npz"
SERIES = ("ax_o", "ay_o", "x_i", "y_i", "cage_speed", "spin_speed", "displacement", "P_i", "F_o")
METRICS = ("ptp", "rms", "kurtosis")


def make_reference(variant: str) -> dict[str, np.ndarray]:
    ds = bearstudy.simulate(variant=variant, duration=0.01, settle=0.002, sample_rate=20000)
    out = {f"{variant}/{name}": ds[name].values for name in SERIES + METRICS}
    out[f"{variant}/n_accepted"] = np.array(ds.attrs["n_accepted"])
    return out


@pytest.mark.parametrize("variant", ["consistent", "paper"])
def test_variant_reproduces_stored_reference(variant):
    ref = np.load(REFERENCE)
    new = make_reference(variant)
    assert int(new[f"{variant}/n_accepted"]) == int(ref[f"{variant}/n_accepted"])
    for name in SERIES + METRICS:
        key = f"{variant}/{name}"
        scale = np.max(np.abs(ref[key]))
        np.testing.assert_allclose(new[key], ref[key], rtol=1e-9, atol=1e-9 * scale, err_msg=key)
