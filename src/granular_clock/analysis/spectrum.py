"""Power spectrum as the Fourier transform of the autocorrelation (paper, Fig. 2a).

[`Spectrum`][granular_clock.analysis.spectrum.Spectrum] follows the freud pattern: configure in
``__init__``, ``compute(t, signal)`` returns ``self``, results are read-only properties that refuse
to be read before ``compute``, ``plot(ax=None)`` draws the result.

Estimator (Blackman--Tukey)
---------------------------
With ``x`` the signal minus its mean, sampled every ``dt``, and ``C(k)`` its biased
autocovariance ([`autocovariance`][granular_clock.analysis.correlation.autocovariance]),

    S(f) = dt * sum_{|k| <= M} w(k) C(k) exp(-2 pi i f k dt),
    w(k) = (1 + cos(pi k / M)) / 2              (Hann lag window),

and the one-sided power is ``P(f) = 2 S(f)`` for ``f > 0`` (``P(0) = S(0)``), so
that ``int_0^{1/(2 dt)} P df = var(x)``.  Without a lag window (``M = n - 1``) this
is the periodogram, whose relative error is 100 % whatever the record length; the
window trades frequency resolution ``~ 2 / (M dt)`` for a relative error of
about ``sqrt(0.75 M / n)`` (Blackman & Tukey).  The default ``M = n / 3``
resolves the peak of a clock that wanders by 20-30 % (its width is
``~ 0.25 f0``) once the record holds ten cycles or more.  The transform is
zero-padded ``oversample`` times so that the peak can be located between bins.

Peak
----
The main peak is the highest local maximum of ``P`` at ``f > 0``; its frequency and
height are refined by a parabola through the three grid points around it.  A
spectrum without a local maximum (a monotonically falling, red spectrum) has no
peak: ``peak_frequency`` is NaN.  ``quality_factor = f0 / FWHM``;
``peak_to_background = P(f0) / median(P)`` over ``0 < f <= 1/(2 dt)``.
Satellite peaks: the other local maxima within ``satellite_window * f0`` of ``f0``
whose height is at least ``satellite_min_ratio`` of the main peak *and* that stand
significantly above the spectrum around them (below).

Confidence band and significance
--------------------------------
The lag-windowed estimate is distributed as ``S(f) chi^2_nu / nu`` with
``nu = 2 n / sum_k w(k)^2`` equivalent degrees of freedom (``8 n / (3 M)`` for the
Hann window: 8 at the default ``M = n / 3``), so the pointwise ``level`` band of
the true spectrum is ``[nu P / chi^2_nu(1 - a/2), nu P / chi^2_nu(a/2)]``, ``a =
1 - level``
([`Spectrum.confidence_band`][granular_clock.analysis.spectrum.Spectrum.confidence_band]). A local
maximum is a peak only if it stands above its valley, the higher of the two minima that separate it
from higher ground on either side (its topographic prominence, scipy.signal's ``peak_prominences``):
the ratio of two estimates more than a bandwidth apart is ``F(nu, nu)``-distributed when the
spectrum is flat between them, and a candidate is kept when ``P_peak / P_valley`` exceeds the
``1 - significance / k`` quantile of ``F(nu, nu)``, ``k`` the number of candidates (Bonferroni: at
most a ``significance`` chance, 1 % by default, that any noise wiggle passes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.analysis.correlation import autocovariance
from granular_clock.analysis.signals import as_signal
from granular_clock.errors import UserInputError


class NotComputedError(RuntimeError):
    """A result of an analysis object was read before ``compute`` was called."""


@dataclass(frozen=True)
class SpectralPeak:
    """A local maximum of a power spectrum.

    Attributes
    ----------
    frequency : float
        In ``1 / sqrt(sigma1/g)``.
    power : float
        One-sided power spectral density at the maximum.
    relative_power : float
        ``power`` over the main peak's power.
    """

    frequency: float
    power: float
    relative_power: float


def lag_window(max_lag: int) -> NDArray[np.float64]:
    """Hann lag window ``w(k) = (1 + cos(pi k / M)) / 2`` for ``k = 0 .. M``."""
    if max_lag == 0:
        return np.ones(1)
    k = np.arange(max_lag + 1)
    return 0.5 * (1.0 + np.cos(np.pi * k / max_lag))


def _parabolic(values: NDArray[np.float64], i: int) -> tuple[float, float]:
    """Offset in bins and height of the vertex of the parabola through i-1, i, i+1."""
    # kept: scipy.signal locates peaks on the grid only, with no sub-bin vertex
    y0, y1, y2 = values[i - 1], values[i], values[i + 1]
    curvature = y0 - 2.0 * y1 + y2
    if curvature >= 0:  # flat top: keep the grid point
        return 0.0, float(y1)
    delta = 0.5 * (y0 - y2) / curvature
    return float(delta), float(y1 - 0.25 * (y0 - y2) * delta)


class Spectrum:
    """Autocorrelation and power spectrum of one uniformly sampled signal.

    Parameters
    ----------
    max_lag : float or None
        Largest lag ``M dt`` kept in the autocorrelation, in time units; ``None``
        means a third of the record.  Rounded to whole samples.
    oversample : int
        Zero-padding factor of the Fourier transform (grid spacing
        ``1 / (oversample * 2 M dt)``), >= 1.
    satellite_window : float
        Satellite peaks are searched within ``satellite_window * f0`` of the main
        peak ``f0``.
    satellite_min_ratio : float
        Smallest height of a satellite relative to the main peak.
    significance : float
        Family-wise false-alarm probability of the satellites' test (module doc).

    Examples
    --------
    >>> spectrum = Spectrum().compute(t, n_left[:, 0])   # doctest: +SKIP
    >>> spectrum.peak_period                             # doctest: +SKIP
    """

    def __init__(
        self,
        *,
        max_lag: float | None = None,
        oversample: int = 8,
        satellite_window: float = 0.5,
        satellite_min_ratio: float = 0.05,
        significance: float = 0.01,
    ) -> None:
        if max_lag is not None and not (math.isfinite(max_lag) and max_lag > 0):
            raise UserInputError(f"max_lag must be a positive time or None, got {max_lag!r}")
        if isinstance(oversample, bool) or int(oversample) != oversample or oversample < 1:
            raise UserInputError(f"oversample must be an integer >= 1, got {oversample!r}")
        if not satellite_window > 0:
            raise UserInputError(f"satellite_window must be > 0, got {satellite_window!r}")
        if not 0 < satellite_min_ratio <= 1:
            raise UserInputError(
                f"satellite_min_ratio must be in (0, 1], got {satellite_min_ratio!r}"
            )
        self._max_lag_time = max_lag
        self._oversample = int(oversample)
        self._satellite_window = float(satellite_window)
        self._satellite_min_ratio = float(satellite_min_ratio)
        if not 0 < significance < 1:
            raise UserInputError(f"significance must be in (0, 1), got {significance!r}")
        self._significance = float(significance)
        self._results: dict[str, Any] | None = None

    # -- computation ----------------------------------------------------------------
    def compute(self, t: ArrayLike, signal: ArrayLike) -> Spectrum:
        """Compute autocorrelation, spectrum and peaks of ``signal``.

        Parameters
        ----------
        t : array_like, shape (n,)
            Uniform sample times.
        signal : array_like, shape (n,)
            One species' fraction in box L (or any real signal).  Pass the
            stationary part: nothing is cut here.

        Returns
        -------
        Spectrum
            ``self``.
        """
        t, x, dt = as_signal(t, signal)
        if x.shape[1] != 1:
            raise UserInputError(
                f"Spectrum.compute takes one signal of shape (n,), got shape {x.shape}"
            )
        x = x[:, 0]
        n = x.shape[0]
        if self._max_lag_time is None:
            lag = max(2, n // 3)
        else:
            lag = int(round(self._max_lag_time / dt))
            if not 2 <= lag <= n - 1:
                raise UserInputError(
                    f"max_lag = {self._max_lag_time:g} is {lag} samples; it must lie in "
                    f"[2, {n - 1}] samples of dt = {dt:g}"
                )
        # kept: the Blackman-Tukey estimate (the windowed autocovariance's transform)
        # has no scipy.signal counterpart (welch and periodogram average segments)
        cov = autocovariance(x, lag)
        variance = float(cov[0])
        window = lag_window(lag)
        # equivalent degrees of freedom: 2 n / sum over k = -M..M of w(k)^2
        dof = 2.0 * n / float(window[0] ** 2 + 2.0 * np.sum(window[1:] ** 2))
        weighted = cov * window
        size = 1 << int(np.ceil(np.log2(self._oversample * 2 * lag)))
        padded = np.zeros(size)
        padded[: lag + 1] = weighted
        padded[size - lag :] = weighted[1:][::-1]
        two_sided = dt * np.fft.rfft(padded).real
        frequency = np.fft.rfftfreq(size, dt).astype(np.float64)
        power = 2.0 * two_sided
        power[0] = two_sided[0]
        np.maximum(power, 0.0, out=power)  # the Hann-windowed estimate can dip below 0
        with np.errstate(invalid="ignore", divide="ignore"):
            rho = cov / variance if variance > 0 else np.full_like(cov, np.nan)
        self._results = {
            "dt": dt,
            "max_lag_samples": lag,
            "lags": np.arange(lag + 1) * dt,
            "autocovariance": cov,
            "autocorrelation": rho,
            "variance": variance,
            "frequency": frequency,
            "power": power,
            "dof": dof,
            **self._peaks(frequency, power, variance, dof),
        }
        return self

    def _peaks(
        self, frequency: NDArray[np.float64], power: NDArray[np.float64], variance: float,
        dof: float,
    ) -> dict[str, Any]:
        none = {
            "peak_frequency": math.nan,
            "peak_power": math.nan,
            "quality_factor": math.nan,
            "peak_to_background": math.nan,
            "satellites": (),
        }
        if not variance > 0:
            return none
        # The local maxima and the half-power width are scipy.signal's find_peaks and
        # peak_widths (the main peak refined by a parabola through its three bins).
        from scipy.signal import find_peaks, peak_prominences, peak_widths
        from scipy.stats import f as f_distribution

        maxima, _ = find_peaks(power)
        if maxima.size == 0:
            return none
        main = int(maxima[np.argmax(power[maxima])])
        df = frequency[1] - frequency[0]
        delta, peak_power = _parabolic(power, main)
        f0 = (main + delta) * df
        half = 0.5 * peak_power
        # peak_widths measures at power[main] - rel_height * prominence: this
        # prominence puts that level at half the (refined) peak power, and bases at
        # the two ends let it walk the whole spectrum.
        prominence = np.array([2.0 * (power[main] - half)])
        _, _, left_ip, right_ip = peak_widths(
            power, [main], rel_height=0.5,
            prominence_data=(prominence, np.array([0]), np.array([power.size - 1])),
        )
        left, right = float(left_ip[0]), float(right_ip[0])
        if (left == 0 and power[0] > half) or (right == power.size - 1 and power[-1] > half):
            fwhm = math.nan  # the peak never falls to half power on one side
        else:
            fwhm = (right - left) * df
        background = float(np.median(power[1:]))
        candidates = [int(i) for i in maxima
                      if i != main and abs(frequency[i] - f0) <= self._satellite_window * f0
                      and power[i] / peak_power >= self._satellite_min_ratio]
        satellites = []
        if candidates:
            prominence = peak_prominences(power, candidates)[0]
            threshold = float(f_distribution.ppf(1.0 - self._significance / len(candidates),
                                                 dof, dof))
            for i, p in zip(candidates, prominence, strict=True):
                valley = power[i] - p
                if valley <= 0 or power[i] / valley > threshold:
                    satellites.append(SpectralPeak(float(frequency[i]), float(power[i]),
                                                   float(power[i] / peak_power)))
        satellites.sort(key=lambda p: -p.power)
        return {
            "peak_frequency": float(f0),
            "peak_power": float(peak_power),
            "quality_factor": float(f0 / fwhm) if fwhm > 0 else math.nan,
            "peak_to_background": float(peak_power / background) if background > 0 else math.inf,
            "satellites": tuple(satellites),
        }

    # -- results --------------------------------------------------------------------
    def _get(self, key: str, name: str | None = None) -> Any:
        if self._results is None:
            raise NotComputedError(
                f"Spectrum.{name or key} is not available yet: call compute(t, signal) first"
            )
        return self._results[key]

    @property
    def lags(self) -> NDArray[np.float64]:
        """Lags ``k dt``, ``k = 0 .. M``, shape (M + 1,), time units."""
        return self._get("lags")

    @property
    def autocovariance(self) -> NDArray[np.float64]:
        """Biased autocovariance ``C(k)``, shape (M + 1,)."""
        return self._get("autocovariance")

    @property
    def autocorrelation(self) -> NDArray[np.float64]:
        """Normalised autocorrelation ``C(k) / C(0)``, shape (M + 1,); NaN if constant."""
        return self._get("autocorrelation")

    @property
    def variance(self) -> float:
        """Variance of the signal, ``C(0)``."""
        return self._get("variance")

    @property
    def frequency(self) -> NDArray[np.float64]:
        """Frequency grid from 0 to ``1/(2 dt)``, shape (K,), in ``1/sqrt(sigma1/g)``."""
        return self._get("frequency")

    @property
    def power(self) -> NDArray[np.float64]:
        """One-sided power spectral density on
        [`frequency`][granular_clock.analysis.spectrum.Spectrum.frequency], shape (K,)."""
        return self._get("power")

    @property
    def resolution(self) -> float:
        """Frequency resolution ``1 / (M dt)`` of the lag-windowed estimate."""
        return 1.0 / (self._get("max_lag_samples", "resolution") * self._get("dt"))

    @property
    def peak_frequency(self) -> float:
        """Frequency ``f0`` of the main peak (parabolic refinement); NaN if none."""
        return self._get("peak_frequency")

    @property
    def peak_period(self) -> float:
        """``1 / f0``, time units; NaN if there is no peak."""
        f0 = self._get("peak_frequency", "peak_period")
        return 1.0 / f0 if f0 > 0 else math.nan

    @property
    def peak_power(self) -> float:
        """Height of the main peak (parabolic refinement); NaN if none."""
        return self._get("peak_power")

    @property
    def quality_factor(self) -> float:
        """``f0 / FWHM`` of the main peak; NaN if the half maximum is not reached."""
        return self._get("quality_factor")

    @property
    def peak_to_background(self) -> float:
        """Main peak height over the median of the spectrum at ``f > 0``."""
        return self._get("peak_to_background")

    @property
    def satellites(self) -> tuple[SpectralPeak, ...]:
        """Secondary peaks around the main one that pass the significance test,
        highest first."""
        return self._get("satellites")

    @property
    def dof(self) -> float:
        """Equivalent degrees of freedom ``nu`` of the estimate (module doc)."""
        return self._get("dof")

    def confidence_band(self, level: float = 0.95) -> tuple[NDArray[np.float64],
                                                            NDArray[np.float64]]:
        """Pointwise ``level`` confidence band ``(lower, upper)`` of the true spectrum
        on [`frequency`][granular_clock.analysis.spectrum.Spectrum.frequency] (chi-square with
        [`dof`][granular_clock.analysis.spectrum.Spectrum.dof] degrees of freedom)."""
        from scipy.stats import chi2

        if not 0 < level < 1:
            raise UserInputError(f"level must be in (0, 1), got {level!r}")
        nu, power = self._get("dof", "confidence_band"), self.power
        a = 1.0 - level
        return (nu * power / chi2.ppf(1.0 - a / 2, nu), nu * power / chi2.ppf(a / 2, nu))

    # -- plotting -------------------------------------------------------------------
    def plot(self, ax: Any = None) -> Any:
        """Draw the power spectrum (log power) with the main and satellite peaks.

        Parameters
        ----------
        ax : matplotlib Axes or None
            Axes to draw on; ``None`` makes a new figure.

        Returns
        -------
        matplotlib Axes
        """
        frequency, power = self.frequency, self.power
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots()
        positive = power > 0
        lower, upper = self.confidence_band()
        ax.fill_between(frequency[positive], lower[positive], upper[positive], color="0.85",
                        lw=0, label=f"95 % band ({self.dof:.0f} dof)")
        ax.semilogy(frequency[positive], power[positive], lw=1.0, color="k")
        if math.isfinite(self.peak_frequency):
            ax.axvline(self.peak_frequency, color="C3", lw=0.8, ls="--",
                       label=f"peak, period {self.peak_period:.4g}")
            for peak in self.satellites:
                ax.plot(peak.frequency, peak.power, "o", color="C0", ms=4)
            ax.set_xlim(0, min(frequency[-1], 4 * self.peak_frequency))
            ax.legend(frameon=False)
        ax.set_xlabel(r"frequency $f$ [$(g/\sigma_1)^{1/2}$]")
        ax.set_ylabel("power spectral density")
        return ax
