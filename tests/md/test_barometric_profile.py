"""A dilute elastic gas above the thermal floor has the barometric profile.

With ``alpha = 1`` the thermal floor is a heat bath at ``T_G``: the stationary
state is canonical, so centre heights are distributed as ``exp(-m g y / T_G)`` on
``[r, H - r]`` and each species' kinetic temperature is ``T_G``.  (This holds even
for free flights between floor contacts, so it tests the floor's velocity law and
its mass dependence directly.)

The gas is made dilute so that excluded volume is negligible: 30 discs of
diameter 0.25 over a floor of width 1000, scale heights 2 and 1, so the area
fraction at the floor is about ``(20/2000 + 10/1000) * pi/16 = 0.004`` and the
second-virial correction to the profile (``~ B2 rho ~ 0.2 %``) is below the
statistical error (about 1 %).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import mean_and_error
from scipy.integrate import quad

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

SPECIES = (Species("light", 20, 0.25, 1.0), Species("heavy", 10, 0.25, 2.0))
W, H, GAMMA, G = 1000.0, 20.0, 0.1, 1.0
T_G = GAMMA * G * H  # 2.0: scale heights T_G/(m g) of 2 and 1 for the two masses


def truncated_exponential_moment(k: int, scale: float, length: float) -> float:
    """``<u^k>`` for the density ``exp(-u/scale)`` on ``[0, length]``."""
    norm = quad(lambda u: math.exp(-u / scale), 0, length)[0]
    return quad(lambda u: u**k * math.exp(-u / scale), 0, length)[0] / norm


@pytest.fixture(scope="module")
def dilute_gas():
    config = SimulationConfig(
        species=SPECIES, W=W, H=H, partition_height=0.0, g=G, gamma=GAMMA, alpha=1.0,
        floor="thermal", initial="random", seed=7, duration=1.0,
    )
    sim = Simulation(config)
    # relaxation: every disc meets the floor within a few flight times (~3)
    sim.advance(50.0)
    interval, n_samples = 1.0, 4000
    heights, kinetic = [], []
    for k in range(1, n_samples + 1):
        sim.advance(50.0 + k * interval)
        snap = sim.snapshot()
        heights.append(snap["y"] - sim.radius)
        kinetic.append(0.5 * sim.mass * (snap["vx"] ** 2 + snap["vy"] ** 2))
    return sim, np.array(heights), np.array(kinetic)


@pytest.mark.parametrize("s", [0, 1])
def test_dilute_gas_follows_the_barometric_law(dilute_gas, s):
    sim, heights, _ = dilute_gas
    members = sim.species == s
    scale = T_G / (SPECIES[s].mass * G)
    length = H - SPECIES[s].diameter  # the centre lives on [r, H - r]
    u = heights[:, members]
    assert u.min() >= -1e-9 and u.max() <= length + 1e-9
    # Per sample, the species average of u, u^2 and of the indicator of u > scale.
    # Their time series are correlated over about one flight (2 <v_y>/g ~ 2-4 time
    # units, a few samples); mean_and_error's blocks are checked to be >= 5 tau_int
    # long.  The errors come out at ~1 % of the means: 4 sigma is a ~1e-4 false
    # alarm per check, while a profile at the wrong temperature (|N(0,sigma)| floor:
    # T = 2/3 T_G) would be 30 % off.
    for k in (1, 2):
        mean, err = mean_and_error((u**k).mean(axis=1))
        theory = truncated_exponential_moment(k, scale, length)
        assert abs(mean - theory) < 4 * err, (k, mean, theory, err)
        assert err < 0.03 * theory  # the test has the power it claims
    above = (u > scale).mean(axis=1)
    mean, err = mean_and_error(above)
    theory = (math.exp(-1) - math.exp(-length / scale)) / (1 - math.exp(-length / scale))
    assert abs(mean - theory) < 4 * err, (mean, theory, err)


@pytest.mark.parametrize("s", [0, 1])
def test_dilute_gas_species_share_the_floor_temperature(dilute_gas, s):
    sim, _, kinetic = dilute_gas
    members = sim.species == s
    # 2D kinetic temperature <m |v|^2 / 2> = T_G for both masses (equipartition);
    # and the kinetic energy of one disc is exponential (Maxwellian velocities),
    # so <E^2> = 2 T_G^2.  Errors from block averaging as above.
    energy = kinetic[:, members]
    mean, err = mean_and_error(energy.mean(axis=1))
    assert abs(mean - T_G) < 4 * err, (mean, err)
    assert err < 0.02 * T_G
    mean2, err2 = mean_and_error((energy**2).mean(axis=1))
    assert abs(mean2 - 2 * T_G**2) < 4 * err2, (mean2, err2)
