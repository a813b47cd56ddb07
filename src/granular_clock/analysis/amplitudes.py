"""Asymmetry and oscillation amplitudes of the fractions ``n_left`` (paper, Fig. 2a).

All functions take the stationary part (see
[`stationary_part`][granular_clock.analysis.stationary.stationary_part]) and return one value per
species.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.analysis.cycles import find_cycles
from granular_clock.analysis.signals import as_signal


def asymmetry_amplitude(n_left: ArrayLike) -> NDArray[np.float64]:
    """``A_asym = < |n(t) - 1/2| >`` per species.

    Parameters
    ----------
    n_left : array_like, shape (n,) or (n, S)
        Fractions in box L over the stationary part.

    Returns
    -------
    ndarray, shape (S,)
        Binomial noise alone around 1/2 gives ``sqrt(2/pi) * sqrt(0.25/N)``:
        0.018 for ``N = 500``, 0.040 for ``N = 100``; a sinusoid of amplitude ``a``
        around 1/2 gives ``2 a / pi``.
    """
    x = np.asarray(n_left, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    return np.mean(np.abs(x - 0.5), axis=0)


def rms_amplitude(n_left: ArrayLike) -> NDArray[np.float64]:
    """``sqrt(2) * std(n)`` per species: the amplitude of a sinusoid of that variance.

    It counts noise too: a sinusoid of amplitude ``a`` plus white noise of
    variance ``s^2`` gives ``sqrt(a^2 + 2 s^2)``.

    Returns
    -------
    ndarray, shape (S,)
    """
    x = np.asarray(n_left, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    return np.sqrt(2.0) * x.std(axis=0)


def oscillation_amplitude(
    t: ArrayLike, n_left: ArrayLike, *, periods: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Half the mean peak-to-peak swing per cycle of the smoothed signal.

    See ``granular_clock.analysis.cycles`` for the smoothing (moving average over 1/8 of the period)
    and the cycle detection. For a sinusoid of amplitude ``a`` this gives ``0.974 a`` plus a small
    positive bias from the residual noise.

    Parameters
    ----------
    t : array_like, shape (n,)
    n_left : array_like, shape (n,) or (n, S)
        Stationary part.
    periods : array_like, shape (S,), or None
        Periods setting the smoothing; ``None`` takes each species' spectral peak.

    Returns
    -------
    ndarray, shape (S,)
        NaN for a species without a complete cycle.
    """
    t, x, _ = as_signal(t, n_left)
    species = x.shape[1]
    hints = [None] * species if periods is None else list(np.broadcast_to(periods, (species,)))
    return np.array(
        [find_cycles(t, x[:, s], period=hints[s]).amplitude for s in range(species)]
    )
