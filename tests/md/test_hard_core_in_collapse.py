"""Long dissipative runs near inelastic collapse keep the hard-core constraints.

At low ``gamma`` and ``alpha`` the discs near the floor collapse into a dense
layer and, without the TC model, would collide infinitely often in finite time.
These runs check, all along: no disc overlaps another, the walls, or the
partition (``geometry_violations`` <= 1e-9: event times are exact to round-off,
~1e-13, so anything larger is a real penetration); a disc never changes side
through the partition; and simulated time keeps advancing with a bounded number
of collisions per unit time.

Rates.  Over a run the mean stays near 4e3 collisions per unit time; without the
TC model (``t_c = 0``) the cold run collapses and spends 2e6 collisions before
t = 23 (tested below), so a mean bound of 2e4 separates the two.  Short bursts
are bounded by the TC model itself: a big disc resting on the partition's tip
under a stack of others collides elastically up to ~2/t_c per unit time (8.5e4
collisions in 0.25 time units were seen, at t_c = 1e-5): the per-interval bound
is 20 discs at 1/t_c.
"""

from __future__ import annotations

import numpy as np
import pytest

from granular_clock.config import SimulationConfig
from granular_clock.md.simulation import Simulation

ROUND_OFF = 1e-9


MEAN_RATE_BOUND = 2e4


@pytest.mark.parametrize(
    ("gamma", "alpha", "partition_height", "t_end"),
    [
        # the default box, half-height partition: nothing should cross at all
        (0.05, 0.9, None, 150.0),
        # a low partition over a collapsed layer: big discs ride up and cross
        (0.01, 0.5, 15.0, 100.0),
    ],
)
def test_collapsing_gas_keeps_discs_apart_and_on_their_side(
    gamma, alpha, partition_height, t_end
):
    config = SimulationConfig(
        gamma=gamma, alpha=alpha, partition_height=partition_height, seed=1, duration=t_end
    )
    sim = Simulation(config)
    wall_h, half = config.wall_height, 0.5 * config.W
    interval = 0.25
    budget_per_chunk = int(20 / config.t_c * interval)
    prev = sim.snapshot()
    crossings = 0
    worst = -np.inf
    for k in range(1, int(round(t_end / interval)) + 1):
        target = k * interval
        stopped = sim.advance(target, max_collisions=sim.collisions + budget_per_chunk)
        assert not stopped, f"over {budget_per_chunk} collisions in the interval up to {target}"
        assert sim.time == target
        snap = sim.snapshot()
        # A disc may change side only by passing over the tip, centre at least r
        # above wall_h when it is at x = W/2.  Between samples it moves at most
        # v_bound * interval (v_bound: twice the fastest speed seen, plus g dt), so
        # one of the two samples must find its centre above wall_h + r - that.
        changed = (prev["x"] < half) != (snap["x"] < half)
        speed = np.hypot(np.concatenate([prev["vx"], snap["vx"]]),
                         np.concatenate([prev["vy"], snap["vy"]]))
        reach = (2.0 * speed.max() + config.g * interval) * interval
        highest = np.maximum(prev["y"], snap["y"])
        illegal = changed & (highest < wall_h + sim.radius - reach)
        assert not np.any(illegal), (
            f"discs {np.nonzero(illegal)[0]} changed side below the partition top "
            f"by t = {target}"
        )
        crossings += int(changed.sum())
        if k % 8 == 0:
            violations = sim.geometry_violations()
            worst = max(worst, max(violations.values()))
            assert max(violations.values()) < ROUND_OFF, (target, violations)
        prev = snap
    assert sim.collisions < MEAN_RATE_BOUND * t_end
    counts = sim.event_counts
    # the runs did provoke what they are meant to test
    assert counts["tc_elastic"] > 0  # the TC model was needed
    assert counts["floor"] > 1000
    if partition_height is not None:
        assert crossings > 0 and counts["corner"] > 0
    assert worst > -0.1  # discs were in contact at the sampled instants


def test_without_the_tc_model_the_cold_run_collapses():
    # the check above can fail: with t_c = 0 the same run stalls in collapse
    config = SimulationConfig(gamma=0.01, alpha=0.5, partition_height=15.0, seed=1,
                              duration=100.0, t_c=0.0)
    sim = Simulation(config)
    stopped = sim.advance(40.0, max_collisions=int(MEAN_RATE_BOUND * 100.0))
    assert stopped and sim.time < 40.0
