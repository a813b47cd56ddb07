"""The thermal floor as the engine applies it: velocities of discs leaving it.

``test_thermal_floor_distribution.py`` checks the function that draws a floor
velocity; this file checks its call in the event loop.  Discs start far from
Maxwellian: at rest a height ``h`` above the floor (``v_x = 0``, arriving with
``v_y = -sqrt(2 g h)``), spaced three diameters apart, so each meets the floor
exactly once at ``t_1 = sqrt(2 h / g)`` and nothing else before we look, a
moment ``eps`` later (asserted: one floor event per disc, no other event but
cell crossings).  The velocity each disc left the floor with follows from its
state then, since it has been in free flight since: ``v_x`` unchanged and
``v_y,out = sqrt(v_y^2 + 2 g (y - r))``.  Repeating with ``set_discs`` (which
keeps the engine's random stream) gives fresh draws.

The laws (README, "Thermal floor"): ``v_x`` Gaussian with variance ``T_G/m``,
``v_y`` Rayleigh with ``<v_y^2> = 2 T_G/m``, for each mass ``m`` (two species,
masses 1 and 4), with ``T_G = gamma m g H`` (reference mass 1) computed here
from ``gamma``, ``g`` and ``H``, at ``g = 2`` so that a formula without ``g``
is off by a factor 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

GAMMA, G, H = 0.25, 2.0, 20.0
T_G = GAMMA * 1.0 * G * H  # 10, with the reference mass m = 1
MASSES = (1.0, 4.0)
DIAMETERS = (1.0, 1.5)
PER_SPECIES = 2000
ROUNDS = 10  # 20,000 floor departures per species
DROP = 0.5  # h: height of the discs' lowest point above the floor at the start
SPACING = 3.0


@pytest.fixture(scope="module")
def departures():
    """Velocities ``(v_x, v_y)`` with which the discs left the floor, per species,
    shape [ROUNDS * PER_SPECIES, 2] each."""
    n = 2 * PER_SPECIES
    width = SPACING * n
    config = SimulationConfig(
        species=(Species("light", PER_SPECIES, DIAMETERS[0], MASSES[0]),
                 Species("heavy", PER_SPECIES, DIAMETERS[1], MASSES[1])),
        W=width, H=H, partition_height=0.0, g=G, gamma=GAMMA, alpha=1.0, floor="thermal",
        initial="random", seed=5, duration=1.0,
    )
    sim = Simulation(config)
    r = sim.radius
    # species interleaved along the floor, so both see the same neighbourhood
    x = np.empty(n)
    for s in (0, 1):
        x[sim.species == s] = SPACING * (2 * np.arange(PER_SPECIES) + s + 0.5)
    y0 = r + DROP
    zero = np.zeros(n)
    t1 = math.sqrt(2 * DROP / G)
    # Discs rise ~1e-5 in eps: none meets another or a wall, and one falls back to
    # the floor within eps only if it left with v_y < g eps / 2 = 1e-6, which the
    # Rayleigh law makes a ~1e-13 chance per departure (so that this short look
    # decides nothing about the law: the statistics below do)
    eps = 1e-6
    out = [[], []]
    t = 0.0
    for _ in range(ROUNDS):
        sim.set_discs(x, y0, zero, zero, t)
        sim.advance(t + t1 + eps)
        counts = sim.event_counts
        assert counts["floor"] == n  # every disc met the floor once
        assert counts["pair"] == counts["wall"] == counts["corner"] == 0
        snap = sim.snapshot()
        height = snap["y"] - r
        assert np.all((height > 0) & (height < 1e-4))
        vy_out = np.sqrt(snap["vy"] ** 2 + 2 * G * height)
        for s in (0, 1):
            members = sim.species == s
            out[s].append(np.column_stack([snap["vx"][members], vy_out[members]]))
        t = sim.time + 1.0
    return [np.concatenate(v) for v in out]


@pytest.mark.parametrize("s", [0, 1])
def test_floor_in_the_engine_emits_maxwell_tangential_velocities_at_T_G(departures, s):
    """Independent draws (one per disc and round): the standard error of a mean of
    ``N = 20,000`` values is its standard deviation over ``sqrt(N)``; 5 standard
    errors (a false alarm ~6e-7 per check).  ``<v_x^2>`` has a relative error of
    ``sqrt(2/N) = 1 %``: a 10 % wrong temperature is 10 errors away, a floor that
    ignores the mass (heavy discs at ``T_G``, not ``T_G/4``) 300, a floor that
    keeps the incoming ``v_x = 0`` gives exactly 0."""
    vx = departures[s][:, 0]
    s2 = T_G / MASSES[s]
    k = 5.0 / math.sqrt(vx.size)
    assert vx.mean() == pytest.approx(0.0, abs=k * math.sqrt(s2))
    assert (vx**2).mean() == pytest.approx(s2, abs=k * math.sqrt(2) * s2)
    # fourth moment of a Gaussian: 3 s2^2 (std of x^4 is sqrt(96) s2^2)
    assert (vx**4).mean() == pytest.approx(3 * s2**2, abs=k * math.sqrt(96) * s2**2)
    assert stats.kstest(vx, stats.norm(scale=math.sqrt(s2)).cdf).pvalue > 1e-3


@pytest.mark.parametrize("s", [0, 1])
def test_floor_in_the_engine_emits_rayleigh_normal_velocities_at_T_G(departures, s):
    """``v_y`` leaving the floor is flux-weighted (Rayleigh, scale ``sqrt(T_G/m)``):
    ``<v_y> = sqrt(pi T_G / 2m)``, ``<v_y^2> = 2 T_G/m`` (``v_y^2`` exponential, its
    standard deviation equal to its mean).  Errors as above, 5 standard errors;
    the mistake ``|N(0, sqrt(T_G/m))|`` halves ``<v_y^2>``: 70 errors away."""
    vy = departures[s][:, 1]
    s2 = T_G / MASSES[s]
    k = 5.0 / math.sqrt(vy.size)
    assert np.all(vy > 0)
    assert vy.mean() == pytest.approx(
        math.sqrt(math.pi * s2 / 2), abs=k * math.sqrt((2 - math.pi / 2) * s2))
    assert (vy**2).mean() == pytest.approx(2 * s2, abs=k * 2 * s2)
    assert stats.kstest(vy, stats.rayleigh(scale=math.sqrt(s2)).cdf).pvalue > 1e-3
    # the two components are drawn independently
    vx = departures[s][:, 0]
    assert abs(np.corrcoef(vx**2, vy**2)[0, 1]) < k


def test_floor_in_the_engine_gives_both_masses_the_same_temperature(departures):
    """Equipartition at the floor: ``<m v_x^2> = T_G`` and ``<m v_y^2> / 2 = T_G`` for
    masses 1 and 4, and the two species agree with each other (difference within
    5 combined standard errors, ``sqrt(2/N)`` and ``sqrt(1/N)`` relative)."""
    n = departures[0].shape[0]
    tx = [MASSES[s] * np.mean(departures[s][:, 0] ** 2) for s in (0, 1)]
    ty = [0.5 * MASSES[s] * np.mean(departures[s][:, 1] ** 2) for s in (0, 1)]
    ex = math.sqrt(2.0 / n) * T_G
    ey = math.sqrt(1.0 / n) * T_G
    assert abs(tx[0] - tx[1]) < 5 * math.sqrt(2) * ex, tx
    assert abs(ty[0] - ty[1]) < 5 * math.sqrt(2) * ey, ty
    for s in (0, 1):
        assert tx[s] == pytest.approx(T_G, abs=5 * ex)
        assert ty[s] == pytest.approx(T_G, abs=5 * ey)
