"""The small numerical tools of cvtlab.numerics against SciPy's (the reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from cvtlab.errors import SolverError
from cvtlab.numerics import Pchip, brent


@pytest.mark.parametrize("f, a, b", [(lambda x: x**3 - 2.0, 0.0, 2.0),
                                     (lambda x: math.cos(x) - x, 0.0, 1.0),
                                     (lambda x: math.exp(x) - 5.0, -3.0, 4.0),
                                     (lambda x: math.tanh(50 * (x - 0.3)), -1.0, 1.0)])
def test_brent_finds_scipys_roots(f, a, b):
    assert brent(f, a, b) == pytest.approx(brentq(f, a, b, xtol=2e-12), abs=4e-12)


def test_brent_refuses_an_unbracketed_root():
    with pytest.raises(SolverError, match="not bracketed"):
        brent(lambda x: x * x + 1.0, -1.0, 1.0)


def test_pchip_equals_scipys_on_random_data():
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = np.sort(rng.uniform(0.0, 10.0, int(rng.integers(2, 12))))
        if np.any(np.diff(x) < 1e-6):
            continue
        y = rng.normal(size=x.size)
        q = np.linspace(x[0], x[-1], 101)
        reference, mine = PchipInterpolator(x, y), Pchip(x, y)
        for order in (0, 1, 2):
            expected = reference(q, order)
            scale = max(1.0, float(np.max(np.abs(expected))))
            assert np.max(np.abs(mine(q, order) - expected)) < 1e-9 * scale
