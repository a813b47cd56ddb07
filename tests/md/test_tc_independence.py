"""Results do not depend on the TC model's duration ``t_c``.

PHYSICS.md: ``t_c`` must be much smaller than a mean free time and the results
must not depend on it.  The default mixture in the default box, at ``gamma = 1``
(near-homogeneous regime) from a random start, is run with the default
``t_c = 1e-5`` and with ``t_c = 1e-6``.  The trajectories separate chaotically
after a few collisions, so the two runs are independent samples of the same
stationary state, and their time averages must agree within their combined
standard errors.

The partition is lowered to ``H/4`` so that small discs cross often enough for
``n_left`` to decorrelate within the run (~10 samples); the big discs' ``n_left``
decorrelates over ~50 samples (~100 time units), too slowly for this run length,
and is not compared.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import mean_and_error

from granular_clock.config import SimulationConfig
from granular_clock.md.simulation import Simulation

BASE = SimulationConfig(gamma=1.0, alpha=0.95, initial="random", seed=4, duration=1.0)
BASE = BASE.replace(partition_height=BASE.H / 4)


def stationary_series(t_c: float) -> dict[str, np.ndarray]:
    sim = Simulation(BASE.replace(t_c=t_c))
    t0, interval, n_samples = 200.0, 2.0, 900  # 200: past the initial fall and mixing
    sim.advance(t0)
    rows = []
    for k in range(1, n_samples + 1):
        sim.advance(t0 + k * interval)
        obs = sim.observe()
        rows.append(np.concatenate([obs["temperature"], obs["n_left"][:1]]))
    rows = np.array(rows)
    return {
        "T_small": rows[:, 0],
        "T_big": rows[:, 1],
        "n_left_small": rows[:, 2],
        # fluctuation of n_left: squared deviation from 1/2, whose mean is the variance
        "n_left_small_var": (rows[:, 2] - 0.5) ** 2,
        "tc_elastic": np.array([sim.event_counts["tc_elastic"]]),
    }


@pytest.fixture(scope="module")
def two_runs():
    return stationary_series(1e-5), stationary_series(1e-6)


@pytest.mark.parametrize("key", ["T_small", "T_big", "n_left_small", "n_left_small_var"])
def test_dividing_t_c_by_ten_leaves_averages_unchanged(two_runs, key):
    # 900 samples, 2 time units apart; correlation times ~1 (T_big) to ~13
    # (n_left) samples, so 10 blocks of 90 samples are >= 5 tau_int long
    # (asserted by mean_and_error).  Two independent runs: the difference of the
    # means has standard error sqrt(e1^2 + e2^2); 4 of them make a false alarm
    # ~1e-4 likely per comparison.  The errors come out at ~1 % of T and ~0.004
    # in n_left, so a t_c effect beyond ~5 % of T or 0.025 in n_left would fail.
    (m1, e1), (m2, e2) = (mean_and_error(run[key], n_blocks=10) for run in two_runs)
    assert abs(m1 - m2) < 4 * math.hypot(e1, e2), (key, m1, e1, m2, e2)


def test_smaller_t_c_makes_fewer_collisions_elastic(two_runs):
    default, smaller = (run["tc_elastic"][0] for run in two_runs)
    assert smaller <= default
