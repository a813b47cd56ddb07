"""Homogeneous cooling of inelastic discs follows Haff's law.

Without gravity and with elastic walls only, a dilute gas of inelastic discs cools
as ``T(t) = T0 / (1 + t/t0)^2``, i.e. ``sqrt(T0/T)`` grows linearly in time with
slope ``1/t0 = (1 - alpha^2) n sigma chi sqrt(pi T0 / m) / 2``: from the energy
lost per collision, ``(1 - alpha^2) m v_n^2 / 4`` with ``<v_n^2> = 4T/m`` over
collisions, and the 2D Enskog collision frequency per disc
``omega = 2 n sigma chi sqrt(pi T/m)``, so ``dT/dt = -(1 - alpha^2) omega T / 2``.
``chi = (1 - 7 phi/16)/(1 - phi)^2`` (Henderson) is the contact value of the pair
correlation at area fraction ``phi``.

The slope is taken with each run's measured starting temperature ``T0`` (600
Maxwellian discs drawn at ``T = 1`` start within ~4 % of it, which moved the
slope by ~2 % and was the larger part of a seed's scatter).  All along, no pair
of discs overlaps (brute-force pair check at every sample).
"""

import math

import numpy as np
import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

L = 100.0
N = 600
ALPHA = 0.95


def cooling_slope(seed: int) -> tuple[float, float, float, float]:
    """Slope of ``sqrt(T0/T)`` against time, the residual of the straight-line fit
    (relative to the spread of ``sqrt(T0/T)``), the final ``T/T0`` and ``T0``."""
    config = SimulationConfig(
        species=(Species("disc", N, 1.0),), W=L, H=L, g=0.0, partition_height=0.0,
        floor="elastic", alpha=ALPHA, initial="random", initial_velocity_temperature=1.0,
        duration=1.0, seed=seed,
    )
    sim = Simulation(config)
    times = np.linspace(0.0, 1000.0, 51)
    temperature = []
    for t in times:
        sim.advance(t)
        temperature.append(sim.observe()["temperature"][0])
        violations = sim.geometry_violations()
        assert max(violations.values()) < 1e-9, (seed, t, violations)
    y = np.sqrt(temperature[0] / np.array(temperature))
    slope, intercept = np.polyfit(times, y, 1)
    residual = float(np.std(y - (slope * times + intercept)) / np.std(y))
    return float(slope), residual, temperature[-1] / temperature[0], temperature[0]


def test_homogeneous_cooling_follows_haff_law():
    n = N / (L * L)
    phi = n * math.pi / 4
    chi = (1 - 7 * phi / 16) / (1 - phi) ** 2
    ratios = []
    for seed in range(4):
        slope, residual, cooled, t0 = cooling_slope(seed)
        # the gas cooled by a factor ~40 along a straight line in sqrt(T0/T)
        assert cooled < 0.05
        assert residual < 0.05
        theory = (1 - ALPHA**2) * n * chi * math.sqrt(math.pi * t0) / 2
        ratios.append(slope / theory)
    # Statistics, measured over 12 seeds (0-11): slope/theory scatters by 0.8 %
    # from seed to seed (600 discs, T at 51 times), and the 12 average 0.995 +-
    # 0.0024; theory's own corrections are of that size (the Sonine coefficient
    # a2 ~ -0.02 of the cooling state at alpha = 0.95 lowers the rate by 3 a2/16 ~
    # 0.35 %; Henderson's chi is good to ~0.5 % at phi = 0.05).  The mean of four
    # seeds has a standard error of 0.4 %: 2 % is a bound of ~4 sigma beyond the
    # -0.5 % offset, and a seed alone must be within 4 % (5 sigma).  A lost 2-3 %
    # of collisions (or of the dissipation per collision) fails.
    assert all(abs(r - 1) < 0.04 for r in ratios), ratios
    assert np.mean(ratios) == pytest.approx(1.0, rel=0.02), ratios
