"""The fitted rate law as the Markov process of the disc numbers
(:mod:`granular_clock.model.markov`), against exact results:

- the stationary distribution of a birth-death process: with a rate that depends
  on the compartment's own ``n`` only, the small discs' count in L is a one-
  dimensional birth-death chain whose stationary law follows from detailed
  balance; the sampled counts of a long realisation match it (chi-square);
- the linear-noise spectrum of a linear system: discs hopping at a constant rate
  ``k`` are independent, so ``n`` has the Lorentzian spectrum
  ``P(f) = 2 (k/N) / (4 k^2 + (2 pi f)^2)`` and variance ``1 / (4 N)`` exactly;
  :func:`lna_spectrum` gives both, and, sampled every ``dt``, the aliased
  spectrum of the exponential autocovariance; the spectrum measured on a
  realisation lies within its own 95 % confidence band of that (at 90 % of the
  frequencies or more: the band is pointwise);
- the thinning is exact with a segregation variable moving between events: the
  escape rate estimated from a realisation whose ``s`` relaxes is the law's.

Shown to fail (by hand): with the thinning bound taken from the current rates
only (``later`` dropped in ``bound_now``) the relaxation test fails; with R's
small discs given L's fractions the birth-death test fails; with the waiting
times doubled the realisation's spectrum leaves its band and the relaxation
test fails.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.stats import chi2

from granular_clock.analysis.spectrum import Spectrum
from granular_clock.model.markov import Segregation, lna_spectrum, markov_run


@dataclass(frozen=True)
class OwnDensity:
    """Small discs leave at ``k exp(-n^2 / a)``, big ones at a constant ``k``."""

    k: float = 1.0
    a: float = 0.4
    name: str = "own-density"

    def rate(self, species, n, m, sigma):
        return self.k * math.exp(-n * n / self.a) if species == 0 else self.k


@dataclass(frozen=True)
class Constant:
    k: float = 0.2
    name: str = "constant"

    def rate(self, species, n, m, sigma):
        return self.k


def test_the_stationary_distribution_of_a_birth_death_process():
    law, N = OwnDensity(), 40
    out = markov_run(law, None, counts=(N, 5), t_end=30_000.0, sample_interval=5.0,
                     start=(N, 0), seed=3)
    counts = np.rint(out["n_left"][200:, 0] * N).astype(int)  # past the start
    # detailed balance: pi(j+1) / pi(j) = up(j) / down(j + 1)
    log_pi = np.zeros(N + 1)
    for j in range(N):
        up = (N - j) * law.rate(0, (N - j) / N, 0.0, 0.0)      # one from R to L
        down = (j + 1) * law.rate(0, (j + 1) / N, 0.0, 0.0)    # one from L to R
        log_pi[j + 1] = log_pi[j] + math.log(up / down)
    pi = np.exp(log_pi - log_pi.max())
    pi /= pi.sum()
    expected = pi * counts.size
    observed = np.bincount(counts, minlength=N + 1).astype(float)
    # cells of at least 20 expected counts (tails merged)
    order = np.argsort(-expected)
    keep = order[: int(np.sum(expected >= 20))]
    rest = np.setdiff1d(np.arange(N + 1), keep)
    obs, exp = observed[keep], expected[keep]
    if rest.size:
        obs = np.append(obs, observed[rest].sum())
        exp = np.append(exp, expected[rest].sum())
    stat = float(np.sum((obs - exp) ** 2 / exp))
    assert chi2.sf(stat, obs.size - 1) > 1e-3, (stat, obs.size)
    assert abs(counts.mean() - np.dot(np.arange(N + 1), pi)) < 0.3


def test_the_linear_noise_spectrum_of_independent_hops_is_exact():
    law, counts = Constant(k=0.2), (200, 50)
    f = np.linspace(0.0, 0.2, 50)
    lna = lna_spectrum(law, None, counts, f)
    assert lna["stable"]
    for a in (0, 1):
        N = counts[a]
        exact = 2.0 * (law.k / N) / (4 * law.k ** 2 + (2 * math.pi * f) ** 2)
        assert np.allclose(lna["power"][a], exact, rtol=1e-6, atol=0)
        assert lna["variance"][a] == pytest.approx(1.0 / (4 * N), rel=1e-6)
        assert math.isnan(lna["peak_period"][a])  # a red spectrum has no peak


def test_a_realisation_lies_within_its_confidence_band_of_the_linear_noise_spectrum():
    law, counts = Constant(k=0.05), (200, 50)
    out = markov_run(law, None, counts=counts, t_end=40_000.0, sample_interval=2.0,
                     start=(100, 25), seed=11)
    spectrum = Spectrum(max_lag=400.0).compute(out["t"], out["n_left"][:, 0])
    f = spectrum.frequency
    lna = lna_spectrum(law, None, counts, f, sample_interval=2.0)
    lower, upper = spectrum.confidence_band(0.95)
    # the estimate's band at f is that of the lag-windowed truth: compare where the
    # window's smoothing is negligible against the spectrum's curvature (f > 2 / M)
    band = f > 2.0 / 400.0
    inside = (lna["power"][0][band] >= lower[band]) & (lna["power"][0][band] <= upper[band])
    assert inside.mean() >= 0.9, inside.mean()


def test_the_sampled_linear_noise_spectrum_is_the_aliased_lorentzian():
    """Sampled every ``dt``, the exponential autocovariance ``C rho^|k|``
    (``rho = exp(-2 k dt)``) has the spectrum ``2 dt C (1 - rho^2) / (1 - 2 rho
    cos(2 pi f dt) + rho^2)``."""
    law, counts, dt = Constant(k=0.05), (200, 50), 2.0
    f = np.linspace(0.0, 0.25, 60)
    lna = lna_spectrum(law, None, counts, f, sample_interval=dt)
    rho = math.exp(-2 * law.k * dt)
    exact = (2 * dt / (4 * counts[0]) * (1 - rho ** 2)
             / (1 - 2 * rho * np.cos(2 * math.pi * f * dt) + rho ** 2))
    assert np.allclose(lna["power"][0], exact, rtol=1e-9, atol=0)


@dataclass(frozen=True)
class Desegregating:
    """Small discs leave at ``k (1 - 0.9 sigma)``, big ones at ``k``."""

    k: float = 0.01
    name: str = "desegregating"

    def rate(self, species, n, m, sigma):
        return self.k * (1.0 - 0.9 * sigma) if species == 0 else self.k


def test_the_thinning_is_exact_while_the_segregation_variable_relaxes():
    """All big discs in L, all small ones in R (``n m = 0`` on both sides) and
    ``s = 1`` at the start: ``sigma = exp(-lam t)`` until the first escape, whose
    time then has the survival ``exp(-H(t))``, ``H(t) = (N_s + N_b) k t - 0.9 N_s
    k (1 - exp(-lam t)) / lam``, the small discs' rate rising as ``s`` relaxes.
    The first escapes of 400 realisations pass a Kolmogorov-Smirnov test."""
    from scipy.stats import kstest

    law, lam, (n_s, n_b) = Desegregating(), 0.05, (20, 5)
    seg = Segregation(lam=lam, offset=0.0, slope=1.0)
    first = []
    for seed in range(400):
        out = markov_run(law, seg, counts=(n_s, n_b), t_end=400.0, sample_interval=400.0,
                         start=(0, n_b), s_start=(1.0, 1.0), seed=seed)
        first.append(float(out["crossings"]["t"][0]))

    def cdf(t):
        t = np.asarray(t)
        H = (n_s + n_b) * law.k * t - 0.9 * n_s * law.k * (1 - np.exp(-lam * t)) / lam
        return 1.0 - np.exp(-H)

    assert kstest(first, cdf).pvalue > 1e-3


def test_a_monotone_linear_noise_spectrum_has_no_peak():
    """The paper's law fitted at gamma = 0.4 with the measured segregation (a
    20,000 + 80,000-unit run): every eigenvalue at the symmetric state is real and
    the spectrum of ``n`` falls monotonically (checked here on a wide log grid),
    so there is no peak period.  Seen failing before the fix: with no complex
    eigenvalue the peak search ran on a grid up to 4e-12 and reported a period of
    4.9e12 from rounding."""
    from granular_clock.analysis.rate_laws import SharedLaw

    law = SharedLaw(A=3.805146752960355, R=5.703532653907678, k0=0.005972284669600172,
                    beta=1.8682675580282198)
    seg = Segregation(lam=0.0014755510768366025, offset=0.17224977722415433,
                      slope=0.6868899664873911)
    f = np.geomspace(1e-8, 1.0, 400)
    lna = lna_spectrum(law, seg, (500, 100), f)
    assert lna["stable"] and np.all(np.abs(lna["eigenvalues"].imag) < 1e-12)
    assert np.all(np.diff(lna["power"][0]) <= 0)
    assert math.isnan(lna["peak_period"][0])
