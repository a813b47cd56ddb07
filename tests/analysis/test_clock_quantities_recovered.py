"""Amplitude, period, cycle spread and phase lag of synthetic clocks of known values.

The clocks are sinusoids whose cycle durations are drawn with a relative spread
``wander`` (20 %, as at N = 600), with binomial noise of 500 small / 100 big discs
and a transient from the paper's Fig. 1a start.  Tolerances follow from that noise
(see each test).
"""

import numpy as np
import pytest

from granular_clock.analysis import (
    Spectrum,
    find_cycles,
    oscillation_amplitude,
    phase_lag,
    stationary_part,
    transient_end,
)
from granular_clock.analysis.synthetic import clock_signal, homogeneous_signal

PERIOD = 1000.0
DT = 5.0
T = np.arange(0.0, 40 * PERIOD, DT)  # 40 cycles
AMPLITUDES = (0.3, 0.35)
SINC = np.sin(np.pi / 8) / (np.pi / 8)  # moving average over P/8 on a sinusoid


def stationary_clock(seed, wander=0.2, lag_cycles=0.1):
    x = clock_signal(
        T, period=PERIOD, amplitudes=AMPLITUDES, lag_cycles=lag_cycles, wander=wander,
        transient=500.0, seed=seed,
    )
    ts, xs, _ = stationary_part(T, x)
    return ts, xs


@pytest.mark.parametrize("seed", range(4))
def test_oscillation_amplitude_is_half_the_mean_swing(seed):
    ts, xs = stationary_clock(seed)
    measured = oscillation_amplitude(ts, xs)
    expected = SINC * np.array(AMPLITUDES)
    # smoothed binomial noise: sigma / sqrt(P / 8 dt) = 0.0044 (small), 0.010 (big);
    # averaged over ~35 cycles the mean swing is good to ~0.002: allow 0.005.
    # sqrt(2) std (the rms amplitude, noise included) would miss by 0.01 or more.
    assert measured == pytest.approx(expected, abs=0.005)


@pytest.mark.parametrize("seed", range(4))
def test_cycle_periods_recover_mean_and_wander(seed):
    ts, xs = stationary_clock(seed)
    for s in range(2):
        cycles = find_cycles(ts, xs[:, s])
        k = cycles.count
        assert 30 <= k <= 40
        # cycles are independent with relative spread 0.2: the mean of k of them is
        # good to 0.2 / sqrt(k) (~3.4 %); allow 3.5 standard errors
        assert cycles.mean_period == pytest.approx(PERIOD, rel=3.5 * 0.2 / np.sqrt(k))
        # standard error of a sample CV ~ CV / sqrt(2 k) = 0.024; allow 3 of them
        assert cycles.period_cv == pytest.approx(0.2, abs=3 * 0.2 / np.sqrt(2 * k))


def test_spectral_period_of_a_steady_noisy_clock_is_exact():
    x = clock_signal(T, period=PERIOD, wander=0.0, seed=5)
    spectrum = Spectrum().compute(T, x[:, 0])
    # no wander: the only error is noise on a sharp peak, far below the 1e-3 grid
    assert spectrum.peak_period == pytest.approx(PERIOD, rel=0.005)


@pytest.mark.parametrize("seed", range(4))
def test_spectral_period_of_a_wandering_clock_is_near_the_mean_period(seed):
    ts, xs = stationary_clock(seed)
    periods = [Spectrum().compute(ts, xs[:, s]).peak_period for s in range(2)]
    # the spectrum's mode sits a few % above the mean period (time spent in long
    # cycles) and wanders by ~6 % with 36 cycles (measured over 30 seeds): 15 %
    assert periods[0] == pytest.approx(PERIOD, rel=0.15)
    # both species share one clock
    assert periods[1] == pytest.approx(periods[0], rel=0.02)


@pytest.mark.parametrize(("seed", "lag"), [(0, 0.1), (1, 0.1), (2, -0.15), (3, 0.25)])
def test_phase_lag_of_big_behind_small_discs(seed, lag):
    ts, xs = stationary_clock(seed, lag_cycles=lag)
    f0 = Spectrum().compute(ts, xs[:, 0]).peak_frequency
    result = phase_lag(ts, xs[:, 0], xs[:, 1], f0)
    # the big discs move against the small ones, lag cycles late
    assert result.antiphase_cycles == pytest.approx(lag, abs=0.01)
    expected_plain = lag + 0.5 if lag <= 0 else lag - 0.5
    assert result.cycles == pytest.approx(expected_plain, abs=0.01)
    assert result.antiphase_time == pytest.approx(lag / f0, rel=0.1)
    assert result.coherence > 0.95


def test_phase_lag_sign_convention_on_pure_delay():
    t = np.arange(0.0, 5000.0, 1.0)
    x = np.sin(2 * np.pi * t / 100.0)
    y = np.sin(2 * np.pi * (t - 20.0) / 100.0)  # y lags x by 20
    result = phase_lag(t, x, y, 0.01)
    assert result.cycles == pytest.approx(0.2, abs=1e-3)
    assert result.time == pytest.approx(20.0, abs=0.1)
    assert phase_lag(t, y, x, 0.01).cycles == pytest.approx(-0.2, abs=1e-3)


def test_transient_from_fig1a_start_is_cut():
    tau = 3000.0
    t = np.arange(0.0, 60000.0, DT)
    x = homogeneous_signal(t, transient=tau, seed=2)
    t_min = transient_end(t, x)
    # n - 1/2 = 0.5 exp(-t/tau) enters the 98 % band of 500 discs (+-0.05) after
    # 1.7-2.3 tau (noise lets it in a little early); the big discs (+-0.12) sooner
    assert 1.4 * tau <= t_min <= 2.6 * tau
    _, xs, _ = stationary_part(t, x)
    # what is left is the homogeneous state: A_asym ~ 0.8 sigma = 0.018, 0.040
    assert np.mean(np.abs(xs[:, 0] - 0.5)) < 0.022
    assert np.mean(np.abs(xs[:, 1] - 0.5)) < 0.045


def test_transient_cut_is_at_least_a_tenth_and_overridable():
    x = homogeneous_signal(T, seed=1)
    assert transient_end(T, x) == pytest.approx(0.1 * T[-1])
    ts, _, t_min = stationary_part(T, x, t_min=12345.0)
    assert t_min == 12345.0
    assert ts[0] >= 12345.0 and ts[0] - 12345.0 < DT
