"""Auto- and cross-covariances of sampled signals (FFT based, biased estimators).

The biased estimator ``C(k) = (1/n) sum_i x_i x_{i+k}`` (mean removed) is the one
whose Fourier transform is the periodogram (Wiener--Khinchin), is positive
semi-definite, and has smaller mean-square error than the unbiased one at large
lags.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.errors import UserInputError


def _fft_length(n: int) -> int:
    """Smallest power of two >= 2 n (zero padding that avoids circular wrap-around)."""
    return 1 << int(np.ceil(np.log2(2 * n)))


def _max_lag(n: int, max_lag: int | None) -> int:
    if max_lag is None:
        return n - 1
    if isinstance(max_lag, bool) or int(max_lag) != max_lag or not 0 <= max_lag < n:
        raise UserInputError(f"max_lag must be an integer in [0, {n - 1}], got {max_lag!r}")
    return int(max_lag)


def autocovariance(x: ArrayLike, max_lag: int | None = None) -> NDArray[np.float64]:
    """Biased autocovariance of a 1-D signal, its mean removed.

    Parameters
    ----------
    x : array_like, shape (n,)
    max_lag : int or None
        Largest lag in samples (default ``n - 1``).

    Returns
    -------
    ndarray, shape (max_lag + 1,)
        ``C(k)`` for ``k = 0 .. max_lag``; ``C(0)`` is the variance.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise UserInputError(f"x must be 1-D, got shape {x.shape}")
    n = x.shape[0]
    lag = _max_lag(n, max_lag)
    y = x - x.mean()
    # kept: only lags 0..max_lag are needed; scipy.signal.correlate computes all 2n-1
    size = _fft_length(n)
    spectrum = np.fft.rfft(y, size)
    cov = np.fft.irfft(spectrum * np.conj(spectrum), size)[: lag + 1] / n
    return cov


def autocorrelation(x: ArrayLike, max_lag: int | None = None) -> NDArray[np.float64]:
    """Normalised autocorrelation ``rho(k) = C(k) / C(0)``.

    A constant signal has no defined correlation: the result is all NaN.

    Parameters
    ----------
    x : array_like, shape (n,)
    max_lag : int or None
        Largest lag in samples (default ``n - 1``).

    Returns
    -------
    ndarray, shape (max_lag + 1,)
    """
    cov = autocovariance(x, max_lag)
    if not cov[0] > 0:
        return np.full_like(cov, np.nan)
    return cov / cov[0]


def cross_covariance(
    x: ArrayLike, y: ArrayLike, max_lag: int | None = None
) -> NDArray[np.float64]:
    """Biased cross-covariance ``C_xy(k) = (1/n) sum_i x_i y_{i+k}``, means removed.

    If ``y(t) = x(t - d)`` (``y`` lags ``x`` by ``d``), ``C_xy`` peaks at ``k = d/dt``.

    Parameters
    ----------
    x, y : array_like, shape (n,)
    max_lag : int or None
        Largest lag in samples (default ``n - 1``).

    Returns
    -------
    ndarray, shape (2 max_lag + 1,)
        ``C_xy(k)`` for ``k = -max_lag .. max_lag``.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 1 or x.shape != y.shape:
        raise UserInputError(
            f"x and y must be 1-D of the same length, got shapes {x.shape} and {y.shape}"
        )
    n = x.shape[0]
    lag = _max_lag(n, max_lag)
    size = _fft_length(n)
    fx = np.fft.rfft(x - x.mean(), size)
    fy = np.fft.rfft(y - y.mean(), size)
    full = np.fft.irfft(np.conj(fx) * fy, size) / n
    return np.concatenate([full[size - lag :], full[: lag + 1]])
