"""The noisy model's spectrum peaks at the deterministic frequency for small D."""

import numpy as np
import pytest

from granular_clock.model import ModelParams, measure_cycle, simulate_model
from granular_clock.model.noise import power_spectrum, spectral_peaks


def test_spectrum_of_weakly_noisy_cycle_peaks_at_deterministic_frequency():
    params = ModelParams(1.75)
    det = measure_cycle(params)
    omega_det = 2 * np.pi / det.period
    run = simulate_model(params, 6000.0, D=1e-6, seed=5, n_realisations=2, dt_sample=1.0,
                         dt=0.02)
    omega, power = power_spectrum(run.y[:, 1000:, 0], 1.0)
    peak = spectral_peaks(omega, power)[0]["omega"]
    # Frequency resolution 2 pi / 5000 = 1.3e-3 rad per bin (~1.8 % of omega_det);
    # allow two bins plus the O(D) shift.
    assert peak == pytest.approx(omega_det, abs=2.6e-3)


def test_power_spectrum_of_pure_sine_has_its_peak_at_the_sine_frequency():
    t = np.arange(4096) * 0.5
    omega, power = power_spectrum(np.sin(0.3 * t), 0.5)
    assert omega[np.argmax(power)] == pytest.approx(0.3, abs=2 * np.pi / (4096 * 0.5))
