"""The vectorised root finder against scipy's brentq, and the fast table lookups against
numpy.interp (bit for bit)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import cvtlab
from cvtlab.errors import SolverError
from cvtlab.model import ModelOptions, build_model
from cvtlab.roots import solve_bracketed


def _kinked(x, c):
    """Smooth far away, a steep step (width 1e-4) at the root: hard for interpolation."""
    return np.exp(3.0 * x) - np.exp(3.0 * c) + 0.3 * np.tanh((x - c) * 1e4)


def test_roots_match_brentq_within_the_tolerance():
    c = np.random.default_rng(7).uniform(0.05, 0.95, 400)
    found = solve_bracketed(lambda x, k: _kinked(x, c[k]), np.zeros(c.size), np.ones(c.size),
                            xtol=0.0, atol=1e-12, indexed=True)
    reference = np.array([brentq(_kinked, 0.0, 1.0, args=(ci,), xtol=1e-15, rtol=1e-15)
                          for ci in c])
    assert np.max(np.abs(found - reference)) <= 1e-12


def test_indexed_and_full_callbacks_give_the_same_roots():
    c = np.random.default_rng(8).uniform(0.1, 0.9, 50)
    full = solve_bracketed(lambda x: _kinked(x, c), np.zeros(c.size), np.ones(c.size))
    indexed = solve_bracketed(lambda x, k: _kinked(x, c[k]), np.zeros(c.size),
                              np.ones(c.size), indexed=True)
    np.testing.assert_array_equal(full, indexed)


def test_each_root_is_independent_of_the_others():
    """Chunked batches rely on it: an element's root does not depend on what else is
    solved beside it (converged elements are frozen, not dropped, until a quarter are)."""
    c = np.random.default_rng(9).uniform(0.1, 0.9, 97)
    together = solve_bracketed(lambda x, k: _kinked(x, c[k]), np.zeros(c.size),
                               np.ones(c.size), indexed=True)
    for part in (slice(0, 1), slice(1, 10), slice(10, 97)):
        alone = solve_bracketed(lambda x, k, p=c[part]: _kinked(x, p[k]),
                                np.zeros(c[part].size), np.ones(c[part].size), indexed=True)
        np.testing.assert_array_equal(alone, together[part])


def test_zero_at_a_bracket_end_and_shapes():
    roots = solve_bracketed(lambda x: x - 1.0, np.array([[1.0, 0.0]]), np.array([[2.0, 1.0]]))
    assert roots.shape == (1, 2)
    np.testing.assert_array_equal(roots, [[1.0, 1.0]])


def test_a_function_that_is_not_finite_inside_the_bracket_is_an_error():
    with pytest.raises(SolverError, match="not finite inside the bracket"):
        solve_bracketed(lambda x: np.where(x > 0.4, np.nan, x - 0.7), np.zeros(1), np.ones(1))


@pytest.mark.parametrize("name", ["baja-gx9-ch440", "thesis-arctic-cat-2004"])
def test_engine_torque_lookup_is_numpys_interp(name):
    engine = build_model(cvtlab.example(name)).engine
    assert engine.slopes is not None  # an evenly spaced table: the arithmetic path
    speeds = np.concatenate([np.random.default_rng(1).uniform(-10.0, 1.3 * engine.speeds[-1],
                                                              20000),
                             engine.speeds, [engine.speeds[-1] * (1 + 1e-12), np.nan, np.inf,
                                             -np.inf]])
    np.testing.assert_array_equal(engine.torque(speeds, 0.7),
                                  0.7 * np.interp(speeds, engine.speeds, engine.torques,
                                                  right=0.0))
    assert engine.torque(300.0) == np.interp(300.0, engine.speeds, engine.torques, right=0.0)


@pytest.mark.parametrize("thrust_model", ["uniform", "creep"])
def test_travel_tables_read_in_one_search_are_numpys_interp(thrust_model):
    model = build_model(cvtlab.example("peer-reference-b"),
                        ModelOptions(thrust_model=thrust_model)).cvt
    s = np.concatenate([np.random.default_rng(2).uniform(model.low_travel - 1e-3,
                                                         model.high_travel + 1e-3, 5000),
                        model.travel, [np.nan]])
    rows = model.tables_at(s)
    for row, table in zip(rows, (model.primary_radius, model.secondary_radius,
                                 model.primary_wrap, model.secondary_wrap,
                                 model.secondary_travel, model.flyweight_coefficient,
                                 model.spring_force), strict=True):
        np.testing.assert_array_equal(row, np.interp(s, model.travel, table))
    # the balance through the tables equals its parts, the public force laws
    s = s[:-1]
    omega = np.random.default_rng(3).uniform(150.0, 400.0, s.size)
    torque = np.random.default_rng(4).uniform(0.0, 30.0, s.size)
    for direction in (1.0, -1.0):
        np.testing.assert_array_equal(
            model.residual(omega, s, torque, direction),
            model.primary_available(omega, s)
            - (model.primary_required(torque, omega, s, direction)
               + direction * model.sheave_friction))
