"""Short event-driven runs of the default mixture land in the expected regimes.

From the paper's Fig. 1a start (small discs in L, big in R):

- at ``gamma = 3`` (floor temperature 555 m g sigma1, barometric heights of 3H)
  the two halves exchange discs in a few time units and the fractions settle at
  1/2 with binomial noise: homogeneous;
- at ``gamma = 0.2`` the 500 small discs stay packed in box L (they cannot climb
  the partition): a stationary asymmetric state;
- at ``gamma = 0.7``, inside the clock window, the clock ticks: periodic.
"""

import pytest

from granular_clock.analysis import analyze_signal, regime_criteria
from granular_clock.analysis.regimes import TOO_SHORT
from granular_clock.config import SimulationConfig
from granular_clock.md.run import simulate


def run_and_analyze(gamma: float, duration: float) -> dict:
    config = SimulationConfig(gamma=gamma, duration=duration, sample_interval=5.0, seed=1)
    result = simulate(config, handle_signals=False)
    ts = result.timeseries
    return analyze_signal(ts["t"], ts["n_left"], temperature=ts["temperature"],
                          mean_height=ts["mean_height"], species_names=result.species_names,
                          counts=[s.count for s in config.species])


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


def test_run_in_the_clock_window_is_periodic():
    """gamma = 0.7 is inside the clock window 0.40-0.90 of the README's sweep: 20000
    time units (8.6 million collisions, ~10 s) from the Fig. 1a start hold about
    ten cycles after the transient.

    Measured for this seed (the margins the test has): both species oscillate with
    an autocorrelation dip of -0.74 (threshold -0.4), 10 cycles (at least 6), cycle
    CV 0.16 (at most 0.5), amplitudes 0.19 / 0.30 (at least 0.1).  A broken clock
    (no exchange through the partition, no segregation, a wrong floor temperature)
    gives no oscillation at all: homogeneous or asymmetric.

    REGRESSION VALUE: the period window [1000, 2500] brackets the README's 1660 at
    gamma = 0.70 (the package's own sweep, not an independent value) with room for
    the 15-30 % cycle-to-cycle wander; measured 1550 for this seed.
    """
    config = SimulationConfig(gamma=0.7, duration=20000.0, sample_interval=5.0, seed=1)
    result = simulate(config, handle_signals=False)
    ts = result.timeseries
    criteria = regime_criteria(ts["t"], ts["n_left"])
    assert criteria.regime == "periodic", criteria
    for species in criteria.species:
        assert species.oscillating and species.cycles >= 6
        assert 1000.0 < species.peak_period < 2500.0  # regression window (docstring)


def test_run_at_the_lower_end_of_the_clock_window_is_intermittent():
    """gamma = 0.38, just above gamma** ~ 0.37 (README: intermittent at 0.36, periodic
    from 0.40): 20000 time units (9.1 million collisions, ~10 s) from the Fig. 1a
    start.  The small discs swing between the two boxes and stay for thousands of
    time units, with no regular period.

    Measured for this seed (the margins): small discs' A_asym 0.24 (threshold 0.15)
    with 3 side switches (at least 1), mean offset 0.07 (an asymmetric state needs
    0.15); 1-2 cycles, far from the 6 of a clock.  A broken engine that freezes
    the mixture (asymmetric) or keeps it mixed (homogeneous) fails.
    """
    config = SimulationConfig(gamma=0.38, duration=20000.0, sample_interval=5.0, seed=1)
    result = simulate(config, handle_signals=False)
    ts = result.timeseries
    criteria = regime_criteria(ts["t"], ts["n_left"])
    assert criteria.regime == "intermittent", criteria
    small = criteria.species[0]
    assert small.asymmetry_amplitude >= 0.15 and small.switches >= 1
    assert not small.oscillating


def test_a_run_shorter_than_one_period_gets_no_regime():
    """Issue "Seams that leak", item 7: ``analyze`` of a 580-unit run of the default
    system (period about 2000) said ``asymmetric``, ``classified: true``.  In its
    stationary part (t = 290-580) the small discs slide from 0.46 to 0.20: the first
    half-swing of the clock, not a frozen state."""
    config = SimulationConfig(duration=580.0, sample_interval=5.0)
    result = simulate(config, handle_signals=False)
    ts = result.timeseries
    summary = analyze_signal(ts["t"], ts["n_left"], species_names=result.species_names,
                             counts=(500, 100))
    assert summary["regime"] == TOO_SHORT and not summary["classified"]
    assert "to reach its state" in summary["reason"]
    assert summary["mixture_formation"] > 0.2


def test_a_sweep_of_short_points_gives_no_verdict(tmp_path):
    """Item 7's sweep: 100,000 collisions a point (150-225 time units) called every
    point asymmetric.  Inside the clock window (0.58, 0.7) the record holds a small
    part of one period; at gamma = 3 the 100 big discs are still climbing from 0.10
    to 0.29 over the stationary part (measured): no point shows a formed state.
    (The rule keeps settled states: test_short_run_at_low_gamma_is_asymmetric and
    test_short_run_at_high_gamma_is_homogeneous above.)"""
    from granular_clock.analysis.sweep import run_sweep

    base = SimulationConfig(duration=None, collisions=100_000, sample_interval=1.0)
    result = run_sweep(base, "gamma", [0.58, 0.7, 3.0], out_dir=tmp_path, max_workers=1,
                       progress=False)
    table = result.table
    assert list(table["regime"]) == [TOO_SHORT] * 3, list(table["regime"])
    assert all("to reach its state" in r for r in table["reason"]), list(table["reason"])
