"""The freud-like Spectrum class: results only after compute, known spectra."""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from granular_clock.analysis import NotComputedError, Spectrum, autocorrelation
from granular_clock.errors import UserInputError

PROPERTIES = [
    "lags", "autocovariance", "autocorrelation", "variance", "frequency", "power",
    "resolution", "peak_frequency", "peak_period", "peak_power", "quality_factor",
    "peak_to_background", "satellites",
]


@pytest.mark.parametrize("name", PROPERTIES)
def test_results_refuse_to_be_read_before_compute(name):
    with pytest.raises(NotComputedError, match=rf"Spectrum\.{name} .*call compute"):
        getattr(Spectrum(), name)


def test_results_are_read_only():
    t = np.arange(1000.0)
    spectrum = Spectrum().compute(t, np.sin(t / 10))
    with pytest.raises(AttributeError):
        spectrum.peak_frequency = 1.0


def test_compute_returns_self():
    spectrum = Spectrum()
    t = np.arange(1000.0)
    assert spectrum.compute(t, np.sin(t / 10)) is spectrum


def test_peak_of_a_sinusoid_is_refined_between_grid_points():
    t = np.arange(4000.0)
    period = 37.3
    spectrum = Spectrum().compute(t, 0.5 + 0.2 * np.sin(2 * np.pi * t / period))
    grid = spectrum.frequency[1]
    assert grid / spectrum.peak_frequency > 5e-4  # the grid alone is coarser than...
    assert spectrum.peak_period == pytest.approx(period, rel=1e-4)  # ...the refinement
    # a pure tone has the width of the lag window's main lobe: FWHM 0.72 / (M dt)
    # for Hann (5.4e-4 here, Q = 50), widened by the biased estimator's (1 - k/n)
    assert 20 < spectrum.quality_factor < 60
    assert spectrum.peak_to_background > 1e3


def test_power_integrates_to_the_variance():
    rng = np.random.default_rng(0)
    t = np.arange(3000.0)
    x = np.sin(2 * np.pi * t / 50) + rng.normal(0, 0.5, t.size)
    spectrum = Spectrum().compute(t, x)
    df = spectrum.frequency[1] - spectrum.frequency[0]
    assert spectrum.power.sum() * df == pytest.approx(x.var(), rel=0.01)
    assert spectrum.variance == pytest.approx(x.var())


def test_autocorrelation_of_a_sinusoid_is_minus_one_at_half_a_period():
    t = np.arange(5000.0)
    rho = autocorrelation(np.sin(2 * np.pi * t / 100))
    # biased estimator: (1 - k/n) cos(2 pi k / P)
    assert rho[50] == pytest.approx(-(1 - 50 / 5000), abs=2e-3)
    assert rho[100] == pytest.approx(1 - 100 / 5000, abs=2e-3)
    assert Spectrum().compute(t, np.sin(2 * np.pi * t / 100)).autocorrelation[50] == (
        pytest.approx(rho[50])
    )


def test_satellite_peak_next_to_the_main_peak_is_reported():
    t = np.arange(8000.0)
    f0 = 0.02
    x = np.sin(2 * np.pi * f0 * t) + 0.4 * np.sin(2 * np.pi * 1.25 * f0 * t)
    spectrum = Spectrum().compute(t, x)
    assert spectrum.peak_frequency == pytest.approx(f0, rel=1e-3)
    assert len(spectrum.satellites) >= 1
    satellite = spectrum.satellites[0]
    assert satellite.frequency == pytest.approx(1.25 * f0, rel=0.01)
    assert satellite.relative_power == pytest.approx(0.16, rel=0.1)  # amplitude ratio^2


def test_constant_signal_has_no_peak():
    t = np.arange(200.0)
    spectrum = Spectrum().compute(t, np.full(t.size, 0.5))
    assert math.isnan(spectrum.peak_frequency)
    assert math.isnan(spectrum.peak_period)
    assert np.all(np.isnan(spectrum.autocorrelation))
    assert spectrum.satellites == ()


def test_bad_input_is_one_clear_error():
    t = np.arange(100.0)
    with pytest.raises(UserInputError, match="one signal of shape"):
        Spectrum().compute(t, np.zeros((100, 2)))
    with pytest.raises(UserInputError, match="uniform spacing"):
        Spectrum().compute(t**1.5, np.zeros(100))
    with pytest.raises(UserInputError, match="max_lag"):
        Spectrum(max_lag=-1.0)
    with pytest.raises(UserInputError, match="at least 16 samples"):
        Spectrum().compute(t[:5], np.zeros(5))


def test_plot_draws_on_given_axes():
    t = np.arange(2000.0)
    ax = Figure().subplots()
    spectrum = Spectrum().compute(t, np.sin(2 * np.pi * t / 40))
    assert spectrum.plot(ax) is ax
    assert len(ax.lines) >= 2  # spectrum and peak marker


def test_peak_width_of_a_lorentzian_is_its_analytic_fwhm():
    """A Lorentzian ``1 / (1 + ((f - f0) / g)^2)`` has FWHM ``2 g`` exactly, so
    ``quality_factor = f0 / (2 g)``.  On a grid of ``g / 50`` the linear
    interpolation of the half-power crossings errs by about ``(df / g)^2 / 8``
    relative, ~5e-5; 1e-3 leaves room.  A spectrum that never falls to half power
    on one side has no width (NaN)."""
    from granular_clock.analysis import Spectrum

    f0, g = 0.01, 2e-4
    frequency = np.arange(0, 0.05, g / 50)
    power = 1.0 / (1.0 + ((frequency - f0) / g) ** 2)
    peaks = Spectrum()._peaks(frequency, power, 1.0, 8.0)
    assert peaks["peak_frequency"] == pytest.approx(f0, rel=1e-6)
    assert peaks["quality_factor"] == pytest.approx(f0 / (2 * g), rel=1e-3)
    plateau = np.array([1.0, 1.2, 1.1, 1.05, 1.0, 0.9])  # never below 0.6
    assert np.isnan(Spectrum()._peaks(np.arange(6.0), plateau, 1.0, 8.0)["quality_factor"])


def _ar1(n: int, phi: float, rng: np.random.Generator) -> np.ndarray:
    from scipy.signal import lfilter

    return lfilter([1.0], [1.0, -phi], rng.standard_normal(n + 500))[500:]


def test_the_confidence_band_covers_the_true_spectrum_at_its_level():
    """AR(1) noise ``x_k = phi x_(k-1) + e_k`` (unit variance ``e``) has the one-sided
    spectrum ``2 / |1 - phi exp(-2 pi i f)|^2``.  At frequencies one bandwidth apart
    (nearly independent estimates), over 40 records, the 90 % band must hold the
    truth 90 % of the time: with 40 x 25 checks the fraction has a standard error
    of about 0.01 (the estimates are not fully independent: 0.04 allowed)."""
    rng = np.random.default_rng(4)
    phi, n = 0.8, 6000
    covered, total = 0, 0
    for _ in range(40):
        spectrum = Spectrum().compute(np.arange(float(n)), _ar1(n, phi, rng))
        f = spectrum.frequency
        lower, upper = spectrum.confidence_band(0.90)
        true = 2.0 / np.abs(1.0 - phi * np.exp(-2j * np.pi * f)) ** 2
        step = int(round(spectrum.resolution * 2 / (f[1] - f[0])))
        picks = np.arange(step, f.size - step, step)[:25]
        covered += int(np.sum((lower[picks] <= true[picks]) & (true[picks] <= upper[picks])))
        total += picks.size
    assert spectrum.dof == pytest.approx(8.0, rel=0.01)  # 8 n / (3 M), M = n / 3
    assert abs(covered / total - 0.90) < 0.04, covered / total


def test_noise_wiggles_are_not_satellites_but_a_real_second_line_is():
    """A clean line in red noise: at 1 % family-wise, at most one record in 30
    may show a satellite (expected 0.3); the old rule (any local maximum above 5 %
    of the peak within half the peak frequency) marks several in most of them.
    A second line of 60 % amplitude at 1.3 f0 is found in nearly every record (the
    test's power at that strength: 29 of these 30; 28 required)."""
    rng = np.random.default_rng(8)
    n, f0 = 8000, 0.01
    t = np.arange(float(n))
    false_alarms = detections = old_rule = 0
    for _ in range(30):
        noise = 0.6 * _ar1(n, 0.9, rng)
        clean = np.sin(2 * np.pi * f0 * t + rng.uniform(0, 2 * np.pi)) + noise
        spectrum = Spectrum().compute(t, clean)
        assert spectrum.peak_frequency == pytest.approx(f0, rel=0.05)
        false_alarms += int(len(spectrum.satellites) > 0)
        loose = Spectrum(significance=1 - 1e-12).compute(t, clean)
        old_rule += int(len(loose.satellites) > 0)
        second = clean + 0.6 * np.sin(2 * np.pi * 1.3 * f0 * t)
        found = Spectrum().compute(t, second).satellites
        detections += int(any(abs(p.frequency - 1.3 * f0) < 0.05 * f0 for p in found))
    assert false_alarms <= 1
    assert old_rule >= 10  # the wiggles are there: the test is what removes them
    assert detections >= 28
