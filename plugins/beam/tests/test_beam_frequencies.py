"""Seed example 1 with the hub locked: the cantilever with tip mass against its exact frequencies."""

import numpy as np
import pytest

from bondflow_beam import natural_frequencies
from bondflow_beam.examples.rotating_beam import CANTILEVER_HZ, rotating_beam


@pytest.fixture(scope="module")
def locked():
    return rotating_beam(locked=True).compile()


def test_first_three_frequencies_within_half_a_percent(locked):
    f = natural_frequencies(locked, count=3)
    # exact: frequency equation of the Euler-Bernoulli cantilever with a point tip mass (e.g. Blevins, Formulas for Natural Frequency and Mode Shape, 1979)
    assert np.all(np.abs(f / np.array(CANTILEVER_HZ) - 1) < 0.005), f


def test_rest_is_an_equilibrium(locked):
    # the linearisation point: F(0, y0, 0) = 0 for the straight beam at rest
    assert np.abs(locked.residual(0.0, locked.y0, np.zeros(locked.n))).max() < 1e-9


def test_consistent_mass_converges_from_above():
    # consistent mass and conforming shape functions make each frequency a Rayleigh-Ritz upper bound
    # that decreases under mesh refinement
    exact = np.array(CANTILEVER_HZ)
    coarse = natural_frequencies(rotating_beam(locked=True, n=3).compile(), count=3)
    fine = natural_frequencies(rotating_beam(locked=True, n=10).compile(), count=3)
    assert np.all(coarse > fine)
    assert np.all(fine > exact * (1 - 1e-4))  # the exact values are given to 4-5 digits
    assert np.abs(coarse[2] / exact[2] - 1) > 10 * np.abs(fine[2] / exact[2] - 1)
