"""The env reproduces its stored reference trace exactly: observations, rewards, ends of
episodes and info, over MPC, fixed and blind cases, both actions and background traffic.
A rewrite of the step (a faster rasteriser, leaner bookkeeping) must pass this."""

from __future__ import annotations

import numpy as np

from tests.reference_trace import PATH, record


def test_env_reproduces_the_reference_trace():
    stored = np.load(PATH)
    fresh = record()
    assert set(fresh) == set(stored.files)
    for key in stored.files:
        a, b = stored[key], fresh[key]
        assert a.shape == b.shape, key
        if a.dtype.kind == "f":
            assert np.array_equal(a, b, equal_nan=True), key
        else:
            assert (a == b).all(), key
