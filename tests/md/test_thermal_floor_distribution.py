"""The thermal floor's velocity law, drawn through the pure-Python path of
``thermal_floor_velocity`` with the engine's own random stream.

The thermal wall (README): ``v_x = sqrt(T/m) N(0,1)`` and the flux-weighted (Rayleigh)
normal component ``p(v_y) ∝ v_y exp(-m v_y^2 / 2T)``, for which ``<v_y> = sqrt(pi T / 2m)``
and ``<v_y^2> = 2 T/m``.  The known mistake ``|N(0, sigma)|`` has ``<v_y^2> = T/m``.

This checks the function; ``test_floor_in_engine.py`` checks its call in the event
loop (which velocity components, which mass, which temperature it is given).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import python_version
from scipy import stats

from granular_clock.md.engine import thermal_floor_velocity
from granular_clock.md.rng import seed_state, uniform_open

N_DRAWS = 40_000


def draw(temperature: float, mass: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = seed_state(seed, stream=1)
    out = np.empty((N_DRAWS, 2))
    with np.errstate(over="ignore"):
        for k in range(N_DRAWS):
            out[k] = python_version(thermal_floor_velocity)(rng, temperature, mass)
    return out[:, 0], out[:, 1]


@pytest.mark.parametrize(("temperature", "mass"), [(1.0, 1.0), (37.5, 4.0)])
def test_floor_emits_rayleigh_normal_and_gaussian_tangential_velocities(temperature, mass):
    vx, vy = draw(temperature, mass, seed=11)
    s2 = temperature / mass
    # Independent draws: the standard error of a mean of N values is std/sqrt(N).
    # 5 standard errors: a false alarm has probability ~6e-7 per check.
    k = 5.0 / math.sqrt(N_DRAWS)
    assert np.all(vy > 0)
    # Rayleigh: mean sqrt(pi s2 / 2), variance (2 - pi/2) s2
    rayleigh_mean = math.sqrt(math.pi * s2 / 2)
    assert vy.mean() == pytest.approx(rayleigh_mean, abs=k * math.sqrt((2 - math.pi / 2) * s2))
    # v_y^2 is exponential with mean 2 s2 (its standard deviation is also 2 s2);
    # |N(0, sqrt(s2))| would give s2, 100 standard errors away
    assert (vy**2).mean() == pytest.approx(2 * s2, abs=k * 2 * s2)
    # v_x: Gaussian, mean 0, variance s2 (the variance of x^2 is 2 s2^2)
    assert vx.mean() == pytest.approx(0.0, abs=k * math.sqrt(s2))
    assert (vx**2).mean() == pytest.approx(s2, abs=k * math.sqrt(2) * s2)
    # whole distributions: Kolmogorov--Smirnov at the 1e-3 level
    assert stats.kstest(vy, stats.rayleigh(scale=math.sqrt(s2)).cdf).pvalue > 1e-3
    assert stats.kstest(vx, stats.norm(scale=math.sqrt(s2)).cdf).pvalue > 1e-3
    # the two components are independent
    assert abs(np.corrcoef(vx, vy)[0, 1]) < 5.0 / math.sqrt(N_DRAWS)


def test_uniform_stream_is_open_and_streams_differ():
    rng = seed_state(3, stream=1)
    u = np.array([uniform_open(rng) for _ in range(N_DRAWS)])
    assert np.all((u > 0) & (u < 1))
    # mean 1/2 and variance 1/12, within 5 standard errors
    assert u.mean() == pytest.approx(0.5, abs=5 * math.sqrt(1 / 12 / N_DRAWS))
    assert u.var() == pytest.approx(1 / 12, abs=5 * math.sqrt(1 / 180 / N_DRAWS))
    assert not np.array_equal(seed_state(3, stream=0), seed_state(3, stream=1))
    assert not np.array_equal(seed_state(3), seed_state(4))
