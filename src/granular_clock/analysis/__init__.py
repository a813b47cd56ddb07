"""Signal analysis: stationary part, amplitudes, spectra, cycles, phase lag, regimes.

A signal is a uniformly sampled time series ``t`` [n] and ``n_left`` [n, S], the
fraction of each species in box L (S = 2: column 0 small discs ``n``, column 1
big discs ``m``); simulation output and model output alike.  Definitions of every
quantity and criterion: ``docs/analysis.md``.
"""

from granular_clock.analysis.amplitudes import (
    asymmetry_amplitude,
    oscillation_amplitude,
    rms_amplitude,
)
from granular_clock.analysis.correlation import (
    autocorrelation,
    autocovariance,
    cross_covariance,
)
from granular_clock.analysis.cycles import Cycles, find_cycles, moving_average
from granular_clock.analysis.phase import PhaseLag, phase_lag
from granular_clock.analysis.regimes import (
    REGIMES,
    RegimeCriteria,
    RegimeThresholds,
    classify,
    regime_criteria,
)
from granular_clock.analysis.signals import as_signal
from granular_clock.analysis.spectrum import NotComputedError, SpectralPeak, Spectrum
from granular_clock.analysis.stationary import stationary_part, transient_end
from granular_clock.analysis.summary import analyze_signal

__all__ = [
    "REGIMES",
    "Cycles",
    "NotComputedError",
    "PhaseLag",
    "RegimeCriteria",
    "analyze_signal",
    "RegimeThresholds",
    "SpectralPeak",
    "Spectrum",
    "as_signal",
    "asymmetry_amplitude",
    "autocorrelation",
    "autocovariance",
    "classify",
    "cross_covariance",
    "find_cycles",
    "moving_average",
    "oscillation_amplitude",
    "phase_lag",
    "regime_criteria",
    "rms_amplitude",
    "stationary_part",
    "transient_end",
]
