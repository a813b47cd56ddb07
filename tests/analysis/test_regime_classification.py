"""The classifier names synthetic signals of known regime correctly (N = 500 + 100)."""

import numpy as np
import pytest

from granular_clock.analysis import RegimeThresholds, classify, regime_criteria
from granular_clock.analysis.synthetic import (
    asymmetric_signal,
    clock_signal,
    homogeneous_signal,
    telegraph_signal,
)
from granular_clock.errors import UserInputError

T = np.arange(0.0, 40000.0, 5.0)
SEEDS = range(5)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("counts", [(500, 100), (500, 500), (100, 100)])
def test_binomial_noise_around_one_half_is_homogeneous(seed, counts):
    x = homogeneous_signal(T, counts=counts, transient=300.0, seed=seed)
    assert classify(T, x) == "homogeneous"


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("wander", [0.0, 0.2, 0.3])
def test_wandering_clock_is_periodic(seed, wander):
    x = clock_signal(T, period=1000.0, wander=wander, transient=500.0, seed=seed)
    assert classify(T, x) == "periodic"


@pytest.mark.parametrize("seed", SEEDS)
def test_small_clock_well_above_binomial_noise_is_periodic(seed):
    # amplitude 0.12: 5.5 (2.4) binomial standard deviations of the small (big) discs
    x = clock_signal(T, period=1000.0, amplitudes=(0.12, 0.12), wander=0.2, seed=seed)
    assert classify(T, x) == "periodic"


@pytest.mark.parametrize("seed", SEEDS)
def test_clock_drowned_in_noise_is_not_periodic(seed):
    # amplitude 0.03 ~ one standard deviation of the big discs' binomial noise
    x = clock_signal(T, period=1000.0, amplitudes=(0.03, 0.03), wander=0.2, seed=seed)
    assert classify(T, x) == "homogeneous"


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("levels", [(0.35, 0.9), (0.45, 0.75), (0.2, 0.5)])
def test_fixed_offset_state_is_asymmetric(seed, levels):
    x = asymmetric_signal(T, levels=levels, transient=300.0, seed=seed)
    assert classify(T, x) == "asymmetric"


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("residence", [750.0, 1500.0, 4000.0])
def test_telegraph_switching_is_intermittent(seed, residence):
    x = telegraph_signal(T, mean_residence=residence, switch_time=100.0, seed=seed)
    assert classify(T, x) == "intermittent"


def test_criteria_report_the_evidence():
    x = asymmetric_signal(T, levels=(0.35, 0.9), seed=0)
    criteria = regime_criteria(T, x)
    assert criteria.regime == "asymmetric"
    small, big = criteria.species
    assert small.mean_offset == pytest.approx(-0.15, abs=0.01)
    assert big.mean_offset == pytest.approx(0.4, abs=0.01)
    assert small.switches == big.switches == 0
    assert not small.oscillating and not big.oscillating
    as_dict = criteria.to_dict()
    assert as_dict["regime"] == "asymmetric"
    assert as_dict["thresholds"]["asymmetry"] == 0.15


def test_thresholds_can_be_changed_and_are_checked():
    x = asymmetric_signal(T, levels=(0.45, 0.62), seed=0)
    assert classify(T, x) == "homogeneous"  # offsets 0.05, 0.12 < 0.15
    assert classify(T, x, thresholds=RegimeThresholds(asymmetry=0.1)) == "asymmetric"
    with pytest.raises(UserInputError, match="asymmetry must be in"):
        RegimeThresholds(asymmetry=0.7)


def test_frozen_state_with_a_noisy_species_about_one_half_is_asymmetric():
    # seen in the simulation at gamma = 0.33: the small discs are frozen in box R
    # (n = 0.05), the big ones hover at 1/2 and their noise once reaches both sides
    rng = np.random.default_rng(5)
    n = 4000
    t = np.arange(n) * 5.0
    small = 0.05 + 0.01 * rng.standard_normal(n)
    big = 0.5 + 0.03 * rng.standard_normal(n)
    big[1300:1400] += 0.2
    big[2600:2700] -= 0.2
    criteria = regime_criteria(t, np.column_stack([small, big]), t_min=0.0)
    assert criteria.species[1].switches >= 1
    assert criteria.species[1].asymmetry_amplitude < 0.15
    assert criteria.regime == "asymmetric"
