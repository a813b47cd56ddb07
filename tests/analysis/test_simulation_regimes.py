"""Short event-driven runs of the default mixture land in the expected regimes.

From the paper's Fig. 1a start (small discs in L, big in R):

- at ``gamma = 3`` (floor temperature 555 m g sigma1, barometric heights of 3H)
  the two halves exchange discs in a few time units and the fractions settle at
  1/2 with binomial noise: homogeneous;
- at ``gamma = 0.2`` the 500 small discs stay packed in box L (they cannot climb
  the partition): a stationary asymmetric state.
"""

import pytest

from granular_clock.analysis import analyze_signal
from granular_clock.config import SimulationConfig
from granular_clock.md.run import simulate


def run_and_analyze(gamma: float, duration: float) -> dict:
    config = SimulationConfig(gamma=gamma, duration=duration, sample_interval=5.0, seed=1)
    result = simulate(config, handle_signals=False)
    ts = result.timeseries
    return analyze_signal(ts["t"], ts["n_left"], temperature=ts["temperature"],
                          mean_height=ts["mean_height"], species_names=result.species_names)


def test_short_run_at_high_gamma_is_homogeneous():
    summary = run_and_analyze(3.0, 2000.0)
    assert summary["regime"] == "homogeneous"
    # binomial noise of 500 (100) discs: sd 0.022 (0.05) per sample; the mean over
    # the few hundred stationary samples (correlated over ~10 samples) is within
    # 0.02 (0.05) of 1/2
    assert summary["mean"]["small"] == pytest.approx(0.5, abs=0.02)
    assert summary["mean"]["big"] == pytest.approx(0.5, abs=0.05)


def test_short_run_at_low_gamma_is_asymmetric():
    summary = run_and_analyze(0.2, 2000.0)
    assert summary["regime"] == "asymmetric"
    assert summary["asymmetry_amplitude"]["small"] > 0.3
