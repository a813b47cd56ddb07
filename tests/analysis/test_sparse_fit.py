"""The sparse regression of the occupancy series
(:mod:`granular_clock.analysis.sparse_fit`) on known odd polynomial systems with
noise:

- a noisy stable focus (``du/dt = a u - b v``, ``dv/dt = b u + a v``, ``a < 0``,
  the linear noise around a symmetric state): the decay ``a``, the rotation
  ``b`` (within 10 %, 25 % for the weaker of the two estimates) and the period;
- a noisy limit cycle of the Hopf normal form (``+ a u - c u r^2``): exactly
  its terms survive, each within 15 %, and the linear period within 5 %.

Shown to fail (by hand): both tests fail without the thresholding
(``iterations = 0``: spurious terms remain) and with the drift taken by central
instead of forward differences (the past given the present is biased).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granular_clock.analysis.sparse_fit import sparse_dynamics

B = 2 * math.pi / 2000.0


def _trajectory(a, c, *, seed=0, t_end=200_000.0, dt=1.0, sample=5.0, noise=1e-3,
                start=0.2):
    rng = np.random.default_rng(seed)
    steps = int(t_end / dt)
    every = int(sample / dt)
    x = np.array([start, 0.0])
    out = np.empty((steps // every, 2))
    kicks = rng.standard_normal((steps, 2)) * noise * math.sqrt(dt)
    for k in range(steps):
        u, v = x
        r2 = u * u + v * v
        x = x + dt * np.array([a * u - B * v - c * u * r2, B * u + a * v - c * v * r2]) + kicks[k]
        if k % every == 0:
            out[k // every] = x
    return np.arange(out.shape[0]) * sample, 0.5 + out


def test_a_noisy_focus_gives_its_decay_and_rotation():
    a = -0.004
    t, n_left = _trajectory(a, 0.0, noise=2e-3, start=0.0)
    fit = sparse_dynamics(t, n_left, window=25.0, threshold=0.1)
    du, dv = fit["coefficients"]["du/dt"], fit["coefficients"]["dv/dt"]
    assert du["u"] == pytest.approx(a, rel=0.1) and dv["v"] == pytest.approx(a, rel=0.1)
    assert du["v"] == pytest.approx(-B, rel=0.1) and dv["u"] == pytest.approx(B, rel=0.25)
    assert fit["growth_rate"] == pytest.approx(a, rel=0.1)
    assert fit["linear_period"] == pytest.approx(2 * math.pi / B, rel=0.1)


def test_a_noisy_limit_cycle_gives_its_normal_form():
    a, c = 0.002, 0.05
    t, n_left = _trajectory(a, c)
    fit = sparse_dynamics(t, n_left, window=25.0, threshold=0.1)
    truth = {"du/dt": {"u": a, "v": -B, "u u u": -c, "u v v": -c},
             "dv/dt": {"u": B, "v": a, "u u v": -c, "v v v": -c}}
    for eq, terms in truth.items():
        found = fit["coefficients"][eq]
        assert set(found) == set(terms), (eq, found)
        for term, value in terms.items():
            assert found[term] == pytest.approx(value, rel=0.15), (eq, term)
    assert fit["linear_period"] == pytest.approx(2 * math.pi / B, rel=0.05)
