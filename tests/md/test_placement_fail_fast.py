"""Random sequential placement refuses at once a packing it would not reach,
naming the packing fraction asked and the largest it reaches, instead of trying
for minutes (see md/initial.py, RSA_REACH_*)."""

import math

import numpy as np
import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError
from granular_clock.md.initial import place_discs, reachable_fraction


class CountingRng:
    """A numpy Generator that counts the positions it draws."""

    def __init__(self, seed: int) -> None:
        self.inner = np.random.default_rng(seed)
        self.draws = 0

    def uniform(self, low, high):
        self.draws += 1
        return self.inner.uniform(low, high)


def n_for(fraction: float, width: float, height: float) -> int:
    return int(fraction * width * height / (math.pi / 4))


def test_a_packing_beyond_reach_is_refused_before_any_try():
    n = n_for(0.54, 30.0, 30.0)
    rng = CountingRng(0)
    with pytest.raises(UserInputError) as info:
        place_discs(np.full(n, 0.5), [(0.0, 30.0, 0.0, 30.0)] * n, 30.0, 30.0, 0.0, rng)
    message = str(info.value)
    assert "54%" in message and "asked" in message and "reaches about" in message
    assert rng.draws == 0


def test_the_papers_box_with_12500_small_discs_is_refused_up_front():
    config = SimulationConfig(species=(Species("small", 12500, 1.0), Species("big", 100, 8.0)),
                              duration=1.0)
    n = config.n_discs
    radius = np.array([0.5] * 12500 + [4.0] * 100)
    half = config.W / 2
    regions = [(0.0, half, 0.0, config.H)] * 12500 + [(half, config.W, 0.0, config.H)] * 100
    rng = CountingRng(0)
    with pytest.raises(UserInputError, match="reaches about"):
        place_discs(radius, regions, config.W, config.H, config.wall_height, rng)
    assert rng.draws == 0 and n == 12600


def test_the_reachable_fraction_is_below_the_jamming_limit_and_grows_with_tries():
    low = reachable_fraction(1000.0, 0.785, 2000)
    high = reachable_fraction(1000.0, 0.785, 20000)
    assert 0.45 < low < high < 0.5472


def test_a_packing_within_reach_is_placed_without_overlap():
    n = n_for(0.45, 20.0, 20.0)
    x, y = place_discs(np.full(n, 0.5), [(0.0, 20.0, 0.0, 20.0)] * n, 20.0, 20.0, 0.0,
                       np.random.default_rng(1))
    d2 = (x[:, None] - x[None, :]) ** 2 + (y[:, None] - y[None, :]) ** 2
    np.fill_diagonal(d2, np.inf)
    assert d2.min() >= 1.0


def test_a_failure_in_the_loop_says_the_fraction_reached():
    # few tries a disc: the estimate lets it start, the loop runs out of tries
    n = n_for(0.50, 20.0, 20.0)
    with pytest.raises(UserInputError) as info:
        place_discs(np.full(n, 0.5), [(0.0, 20.0, 0.0, 20.0)] * n, 20.0, 20.0, 0.0,
                    np.random.default_rng(2), max_attempts=3, check=False)
    assert "reached" in str(info.value) and "asked" in str(info.value)
