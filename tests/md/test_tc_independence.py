"""Results do not depend on the TC model's duration ``t_c``, where the model acts.

The TC model's premise: ``t_c`` must be much smaller than a mean free time and the results
must not depend on it.  That is only worth testing where the TC model acts: in a
near-homogeneous gas (``gamma = 1``) it makes ~3 collisions in 1e5 elastic, and
deleting it changes nothing measurable.  Here a cold, strongly dissipative gas
(200 discs, ``alpha = 0.5``, thermal floor at ``T_G = 2``, i.e. ``gamma = 0.05``
in a 40 x 40 box without partition: a dense layer of ~2 mean heights above the
floor) runs into inelastic collapse within a few time units without the model
(``t_c = 0``: 2e5 collisions before t = 7, tested below); with it, about 1 % of
the collisions are made elastic.  That fraction does not fall tenfold when ``t_c`` is
divided by ten (0.6-1.5 % at either value, over three seeds): the model cuts
collapse sequences short, whose collisions come ever faster, wherever ``t_c``
lies.

The two runs, ``t_c = 1e-5`` (the default) and ``1e-6``, start from the same state
and separate chaotically within a few collisions: they are independent samples
of the same stationary state, and their time averages must agree within their
combined standard errors (block averages, blocks >= 5 correlation times,
asserted by ``md_helpers.mean_and_error``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import mean_and_error

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

BASE = SimulationConfig(
    species=(Species("disc", 200, 1.0, 1.0),), W=40.0, H=40.0, partition_height=0.0,
    gamma=0.05, alpha=0.5, initial="random", seed=1, duration=1.0,
)
T0, INTERVAL, N_SAMPLES = 50.0, 0.5, 500  # 50: past the initial fall and cooling
#: Collisions allowed per sampling interval, ~10 times the mean (~2.5e3 per time
#: unit): a run that collapses stops here instead of running for ever.
BUDGET = 12_000


def stationary_series(t_c: float) -> dict[str, np.ndarray]:
    sim = Simulation(BASE.replace(t_c=t_c))
    n_start = int(round(T0 / INTERVAL))
    rows = []
    for k in range(1, n_start + N_SAMPLES + 1):
        stopped = sim.advance(k * INTERVAL, max_collisions=sim.collisions + BUDGET)
        assert not stopped, f"t_c = {t_c}: over {BUDGET} collisions before t = {sim.time}"
        if k == n_start:
            start = sim.event_counts
            done = sim.collisions
        if k <= n_start:
            continue
        s = sim.snapshot()
        rows.append([0.5 * np.mean(s["vx"] ** 2 + s["vy"] ** 2),
                     (sim.collisions - done) / INTERVAL, np.mean(s["y"])])
        done = sim.collisions
    rows = np.array(rows)
    end = sim.event_counts
    violations = sim.geometry_violations()
    assert max(violations.values()) < 1e-9, violations
    return {
        "temperature": rows[:, 0],
        "collision_rate": rows[:, 1],
        "mean_height": rows[:, 2],
        "collisions": np.array([end["pair"] - start["pair"]]),
        "tc_elastic": np.array([end["tc_elastic"] - start["tc_elastic"]]),
    }


@pytest.fixture(scope="module")
def two_runs():
    return stationary_series(1e-5), stationary_series(1e-6)


def test_tc_model_acts_on_a_measurable_fraction_of_collisions(two_runs):
    # ~6e5 collisions per run, 0.6-1.5 % of them made elastic by the TC model in
    # six runs (three seeds, both t_c): thousands of events, in bursts (a collapse
    # sequence each), so 0.3 % leaves a factor 2 below the lowest seen
    fractions = [run["tc_elastic"][0] / run["collisions"][0] for run in two_runs]
    assert all(f > 0.003 for f in fractions), fractions


@pytest.mark.parametrize("key", ["temperature", "collision_rate"])
def test_dividing_t_c_by_ten_leaves_averages_unchanged(two_runs, key):
    # 500 samples, 0.5 time units apart, in 10 blocks of 50 samples (correlation
    # times ~0.5-0.8 samples for the temperature, 2-4 for the collision rate in
    # six runs of three seeds: the blocks are >= 5 tau_int long, asserted by
    # mean_and_error).  The mean height is not compared: its correlation time
    # reached 8-30 samples in some of those runs, too long for this run length.
    # Two independent runs: the difference of the means has standard error
    # sqrt(e1^2 + e2^2); with 10 blocks each the ratio is t-distributed with ~18
    # degrees of freedom, |t| > 4 has probability ~1e-3 per comparison.  The
    # errors are 1-2 % of the temperature and 3-4 % of the collision rate: a t_c
    # effect above ~8 % and ~20 % would fail.
    (m1, e1), (m2, e2) = (mean_and_error(run[key], n_blocks=10) for run in two_runs)
    assert abs(m1 - m2) < 4 * math.hypot(e1, e2), (key, m1, e1, m2, e2)


def test_without_the_tc_model_the_cold_gas_collapses():
    # the runs above can fail: with t_c = 0 the same gas stalls in collapse,
    # 2e5 collisions (80 time units' worth with the model) before t = 10
    sim = Simulation(BASE.replace(t_c=0.0))
    assert sim.advance(10.0, max_collisions=200_000)
    assert sim.time < 10.0
