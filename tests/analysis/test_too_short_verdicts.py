"""Honest verdicts (issue 11, case 9): a record too short for its slowest
oscillation is "too short to classify", with the reason, and never reports a
period longer than the record.

The signals are the synthetic clock of :mod:`granular_clock.analysis.synthetic`
(amplitudes 0.3 and 0.35, above the 0.2 swing of a large oscillation; period
wandering by 20 %) on the binomial noise of the paper's 500 + 100 discs.
A record of 20 periods must still be classified periodic (the rule must not
swallow real clocks); one of about 1.2 periods must not get a regime.
"""

import numpy as np
import pytest

from granular_clock.analysis.regimes import TOO_SHORT
from granular_clock.analysis.summary import analyze_signal
from granular_clock.analysis.synthetic import (
    asymmetric_signal,
    clock_signal,
    homogeneous_signal,
)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_record_of_about_one_period_is_too_short(seed):
    """Period 1500 in a record of 2000 (the stationary part is 1800 with t_min =
    200): 1.2 periods, fewer than 3."""
    t = np.arange(0.0, 2000.0, 5.0)
    result = analyze_signal(t, clock_signal(t, period=1500.0, seed=seed), t_min=200.0)
    assert result["regime"] == TOO_SHORT
    assert not result["classified"]
    assert "fewer than 3 periods of the swing" in result["reason"]
    record = result["stationary"]["t_max"] - result["stationary"]["t_min"] + 5.0
    for name, period in result["period"].items():
        assert period is None or period <= record / 3, name
    assert result["unresolved_period"]


@pytest.mark.parametrize("seed", [0, 1])
def test_a_record_of_twenty_periods_is_classified(seed):
    t = np.arange(0.0, 20000.0, 5.0)
    result = analyze_signal(t, clock_signal(t, period=1000.0, seed=seed), t_min=0.0)
    assert result["classified"] and result["reason"] is None
    assert result["regime"] == "periodic"
    assert result["period"]["small"] == pytest.approx(1000.0, rel=0.15)


def test_noise_is_classified_even_if_its_estimate_peaks_low():
    """Binomial noise (amplitudes ~0.02-0.05, far below 0.1) stays homogeneous on
    a short record whatever its spectral estimate does at low frequencies."""
    t = np.arange(0.0, 2000.0, 5.0)
    for seed in range(5):
        result = analyze_signal(t, homogeneous_signal(t, seed=seed), t_min=200.0)
        assert result["regime"] == "homogeneous", seed
        record = result["stationary"]["t_max"] - result["stationary"]["t_min"] + 5.0
        for period in result["period"].values():
            assert period is None or period <= record / 3


def test_too_few_samples_is_a_verdict_not_a_traceback():
    t = np.arange(0.0, 50.0, 5.0)  # 10 samples
    result = analyze_signal(t, homogeneous_signal(t))
    assert result["regime"] == TOO_SHORT
    assert "10 samples in the whole record" in result["reason"]
    assert result["period"] == {"small": None, "big": None}


# -- a record still on its way is not a state (issue "Seams that leak", item 7) -----------

def _half_swing(t: np.ndarray, seed: int) -> np.ndarray:
    """From the Fig. 1a start, the small discs' fraction sliding from 1 to 0.2 over
    the whole record (the first half-swing of a clock of period ~2000 seen for 600
    time units), the big discs' settling at 0.12 within 20 time units, on the
    binomial noise of 500 + 100 discs: what ``analyze`` saw of a 580-unit run."""
    rng = np.random.default_rng(seed)
    small = 1.0 - 0.8 * (t - t[0]) / (t[-1] - t[0])
    big = 0.12 * (1.0 - np.exp(-(t - t[0]) / 20.0))
    true = np.column_stack([small, big])
    return rng.binomial((500, 100), true) / np.array([500.0, 100.0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_record_still_on_its_way_gets_no_state_verdict(seed):
    t = np.arange(0.0, 600.0, 5.0)
    result = analyze_signal(t, _half_swing(t, seed), counts=(500, 100))
    assert result["regime"] == TOO_SHORT
    assert not result["classified"]
    assert "to reach its state" in result["reason"] and "small" in result["reason"]
    # the small discs' second half spans 0.2-0.6 (0.65 at its 99th percentile with the
    # noise, 0.675 with the slack): they enter it after about 40 % of the record
    assert 0.3 < result["formation"]["small"] < 0.5
    assert result["mixture_formation"] > 0.2


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_a_settled_state_on_a_short_record_keeps_its_verdict(seed):
    """The rule must not swallow real frozen or homogeneous states: relaxing from the
    Fig. 1a start within 20 time units, they have formed within a few percent of a
    record of 600 time units."""
    t = np.arange(0.0, 600.0, 5.0)
    frozen = analyze_signal(t, asymmetric_signal(t, transient=20.0, seed=seed),
                            counts=(500, 100))
    assert frozen["regime"] == "asymmetric" and frozen["classified"]
    assert frozen["mixture_formation"] < 0.2
    mixed = analyze_signal(t, homogeneous_signal(t, transient=20.0, seed=seed),
                           counts=(500, 100))
    assert mixed["regime"] == "homogeneous" and mixed["classified"]
    assert mixed["mixture_formation"] < 0.2


def test_a_given_t_min_is_the_callers_word():
    """With ``t_min`` given the caller asserts where the transient ends: the
    formation rule, which needs the automatic cut, does not apply."""
    t = np.arange(0.0, 600.0, 5.0)
    result = analyze_signal(t, _half_swing(t, 0), counts=(500, 100), t_min=300.0)
    assert result["classified"]
