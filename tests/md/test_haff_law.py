"""Homogeneous cooling of inelastic discs follows Haff's law.

Without gravity and with elastic walls only, a dilute gas of inelastic discs cools
as ``T(t) = T0 / (1 + t/t0)^2``, i.e. ``sqrt(T0/T)`` grows linearly in time with
slope ``1/t0 = (1 - alpha^2) n sigma chi sqrt(pi T0 / m) / 2``: from the energy
lost per collision, ``(1 - alpha^2) m v_n^2 / 4`` with ``<v_n^2> = 4T/m`` over
collisions, and the 2D Enskog collision frequency per disc
``omega = 2 n sigma chi sqrt(pi T/m)``, so ``dT/dt = -(1 - alpha^2) omega T / 2``.
``chi = (1 - 7 phi/16)/(1 - phi)^2`` (Henderson) is the contact value of the pair
correlation at area fraction ``phi``.
"""

import math

import numpy as np
import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

L = 100.0
N = 600
ALPHA = 0.95


def cooling_slope(seed: int) -> tuple[float, float, float]:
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
    y = np.sqrt(temperature[0] / np.array(temperature))
    slope, intercept = np.polyfit(times, y, 1)
    residual = float(np.std(y - (slope * times + intercept)) / np.std(y))
    return float(slope), residual, temperature[-1] / temperature[0]


def test_homogeneous_cooling_follows_haff_law():
    n = N / (L * L)
    phi = n * math.pi / 4
    chi = (1 - 7 * phi / 16) / (1 - phi) ** 2
    theory = (1 - ALPHA**2) * n * chi * math.sqrt(math.pi) / 2
    slopes = []
    for seed in range(3):
        slope, residual, cooled = cooling_slope(seed)
        # the gas cooled by a factor ~40 along a straight line in sqrt(T0/T)
        assert cooled < 0.05
        assert residual < 0.05
        slopes.append(slope)
    # each seed's slope scatters by ~2 % (600 discs, T measured at 51 times); the
    # mean of three by ~1.2 %; velocity-distribution (a2) and chi corrections are
    # ~1 % at alpha = 0.95, phi = 0.05: 5 % is a 3--4 sigma bound
    assert np.mean(slopes) == pytest.approx(theory, rel=0.05)
