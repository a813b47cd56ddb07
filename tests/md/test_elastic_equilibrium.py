"""Elastic discs above the thermal floor reach equilibrium at the floor temperature.

With ``alpha = 1`` the thermal floor is a heat bath at ``T_G`` and the stationary
state is canonical: every species has kinetic temperature ``<m |v|^2> / 2 = T_G``
whatever its mass or size (equipartition), and the partitioned box is symmetric,
so each species' fraction in box L averages 1/2.

This also pins the floor's velocity law: with the known mistake ``|N(0, sigma)|``
for ``v_y`` a disc leaves the floor with mean energy ``T_G`` but arrives with
``3T/2`` (flux-weighted), so a dilute gas settles at ``T = 2/3 T_G``; this
system, run with that mistake, settled at 0.73 ``T_G``, ~70 standard errors below
the target.  The discs start Maxwellian at ``T_G``, so a floor that kept the
incoming ``v_x`` would not show here: ``test_floor_in_engine.py`` measures what
discs leave the floor with, starting them cold.

System: 60 discs of diameter 1 and mass 1, 12 of diameter 2 and mass 2, in a
30 x 40 box with a partition of height 10 (low, so that discs cross often) at
``T_G = 20`` (scale heights 20 and 10).  The area fraction near the floor is
~0.2: fluid, quickly relaxing (a denser layer of heavy discs showed correlations
lasting thousands of time units, too long for a short test).
"""

from __future__ import annotations

import numpy as np
import pytest
from md_helpers import mean_and_error

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

CONFIG = SimulationConfig(
    species=(Species("small", 60, 1.0, 1.0), Species("big", 12, 2.0, 2.0)),
    W=30.0, H=40.0, partition_height=10.0, g=1.0, gamma=0.5, alpha=1.0, floor="thermal",
    initial="random", seed=11, duration=1.0,
)
T_G = CONFIG.T_G  # 20


@pytest.fixture(scope="module")
def equilibrium_series():
    sim = Simulation(CONFIG)
    # every disc meets the floor every ~10 time units: 100 is well relaxed
    t0 = 100.0
    sim.advance(t0)
    interval, n_samples = 2.0, 4000
    temperature, n_left = [], []
    for k in range(1, n_samples + 1):
        sim.advance(t0 + k * interval)
        obs = sim.observe()
        temperature.append(obs["temperature"])
        n_left.append(obs["n_left"])
    assert max(sim.geometry_violations().values()) < 1e-9
    return np.array(temperature), np.array(n_left)


@pytest.mark.parametrize("s", [0, 1])
def test_elastic_gas_reaches_floor_temperature_in_every_species(equilibrium_series, s):
    temperature, _ = equilibrium_series
    # 4000 samples 2 time units apart, correlation time 1-4 samples: ~1000
    # independent samples; the instantaneous species temperature fluctuates by
    # T_G / sqrt(N_s) (exponential disc energies), so the standard error is
    # ~0.4 % (small) and ~0.7 % (big) of T_G.  Block averages (20 blocks, checked
    # to be >= 5 correlation times long) give the error; 4 sigma bounds it.
    mean, err = mean_and_error(temperature[:, s])
    assert abs(mean - T_G) < 4 * err, (mean, err)
    assert err < 0.015 * T_G  # power: a 6 % bias would fail


@pytest.mark.parametrize("s", [0, 1])
def test_elastic_gas_fills_both_boxes_equally(equilibrium_series, s):
    _, n_left = equilibrium_series
    # n_left decorrelates over ~4 (small) to ~12 (big) samples; same block errors
    mean, err = mean_and_error(n_left[:, s])
    assert abs(mean - 0.5) < 4 * err, (mean, err)
    assert err < 0.02
    assert n_left[:, s].std() > 0.02  # discs do cross over the partition
