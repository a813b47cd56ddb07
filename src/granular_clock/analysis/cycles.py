"""Cycle-by-cycle analysis: smoothed signal, up-crossings, periods, swings.

Definition (see ``docs/analysis.md``)
-------------------------------------
1. Smooth: moving average over ``w`` samples, ``w = round(P / (8 dt))`` where
   ``P`` is the spectral peak period, clipped to ``[1, n / 50]``.  For a sinusoid
   this lowers the amplitude by ``sinc(1/8) = 0.974`` while averaging the
   binomial noise down by ``sqrt(w)``.
2. Centre: ``u = s - mean(s)``; hysteresis ``h = 0.5 std(u)`` (``0.35 a`` for a
   sinusoid of amplitude ``a``).
3. An up-crossing happens when ``u`` rises above ``+h`` after having been below
   ``-h``; its time is that of the last zero of ``u`` before (linear
   interpolation).  Noise excursions smaller than ``2 h`` do not count.
4. A cycle runs from one up-crossing to the next: its period is their time
   difference and its swing ``max(s) - min(s)`` over the cycle.

The oscillation amplitude is half the mean swing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.analysis.signals import as_signal
from granular_clock.errors import UserInputError

#: Smoothing window as a fraction of the period, and its largest share of the record.
SMOOTHING_PER_PERIOD = 1.0 / 8.0
MAX_SMOOTHING_FRACTION = 1.0 / 200.0
HYSTERESIS = 0.5


def moving_average(x: ArrayLike, window: int) -> NDArray[np.float64]:
    """Moving average over ``window`` samples, ``valid`` part only.

    Parameters
    ----------
    x : array_like, shape (n,)
    window : int
        >= 1.

    Returns
    -------
    ndarray, shape (n - window + 1,)
        Sample ``i`` is the mean of ``x[i : i + window]`` (centred at
        ``i + (window - 1) / 2``).
    """
    x = np.asarray(x, dtype=np.float64)
    if window < 1 or window > x.shape[0]:
        raise UserInputError(f"window must be in [1, {x.shape[0]}] samples, got {window}")
    cumulative = np.concatenate([[0.0], np.cumsum(x)])
    return (cumulative[window:] - cumulative[:-window]) / window


def smoothing_window(period: float, dt: float, n: int) -> int:
    """Samples of the moving average for a signal of ``period`` (NaN: the cap)."""
    cap = max(1, int(n * MAX_SMOOTHING_FRACTION))
    if not (math.isfinite(period) and period > 0):
        return cap
    return int(np.clip(round(SMOOTHING_PER_PERIOD * period / dt), 1, cap))


@dataclass(frozen=True)
class Cycles:
    """Cycles of one signal.

    Attributes
    ----------
    crossing_times : ndarray, shape (k + 1,)
        Up-crossing times (time units).
    periods : ndarray, shape (k,)
        Durations of the ``k`` complete cycles.
    swings : ndarray, shape (k,)
        ``max - min`` of the smoothed signal over each cycle.
    window : int
        Moving-average width used, in samples.
    """

    crossing_times: NDArray[np.float64]
    periods: NDArray[np.float64]
    swings: NDArray[np.float64]
    window: int

    @property
    def count(self) -> int:
        """Number of complete cycles."""
        return int(self.periods.size)

    @property
    def mean_period(self) -> float:
        """Mean cycle duration; NaN without a complete cycle."""
        return float(self.periods.mean()) if self.count else math.nan

    @property
    def period_std(self) -> float:
        """Standard deviation of the cycle durations (``ddof = 1``); NaN below 2 cycles."""
        return float(self.periods.std(ddof=1)) if self.count >= 2 else math.nan

    @property
    def period_cv(self) -> float:
        """Coefficient of variation ``period_std / mean_period``."""
        return self.period_std / self.mean_period if self.count >= 2 else math.nan

    @property
    def amplitude(self) -> float:
        """Oscillation amplitude: half the mean swing; NaN without a complete cycle."""
        return float(0.5 * self.swings.mean()) if self.count else math.nan


def find_cycles(
    t: ArrayLike,
    signal: ArrayLike,
    *,
    period: float | None = None,
    window: int | None = None,
    hysteresis: float = HYSTERESIS,
) -> Cycles:
    """Split a signal into cycles between successive up-crossings of its mean.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times.
    signal : array_like, shape (n,)
        One species' signal (its stationary part).
    period : float or None
        Typical period, sets the smoothing window; ``None`` takes the peak of
        [`Spectrum`][granular_clock.analysis.spectrum.Spectrum].
    window : int or None
        Moving-average width in samples, overrides ``period``.
    hysteresis : float
        Half-width of the dead band in units of ``std`` of the smoothed signal.

    Returns
    -------
    Cycles
    """
    t, x, dt = as_signal(t, signal)
    if x.shape[1] != 1:
        raise UserInputError(f"find_cycles takes one signal of shape (n,), got {x.shape}")
    x = x[:, 0]
    n = x.shape[0]
    if window is None:
        if period is None:
            from granular_clock.analysis.spectrum import Spectrum

            period = Spectrum().compute(t, x).peak_period
        window = smoothing_window(period, dt, n)
    smooth = moving_average(x, window)
    times = t[: smooth.size] + 0.5 * (window - 1) * dt
    u = smooth - smooth.mean()
    spread = u.std()
    empty = np.empty(0)
    if not spread > 0:
        return Cycles(empty, empty, empty, window)
    h = hysteresis * spread
    state = np.where(u > h, 1, np.where(u < -h, -1, 0))
    marked = np.flatnonzero(state)
    if marked.size < 2:
        return Cycles(empty, empty, empty, window)
    labels = state[marked]
    rises = marked[1:][(labels[1:] == 1) & (labels[:-1] == -1)]  # first sample above +h
    if rises.size == 0:
        return Cycles(empty, empty, empty, window)
    nonpositive = np.flatnonzero(u <= 0)
    last_below = nonpositive[np.searchsorted(nonpositive, rises) - 1]
    frac = -u[last_below] / (u[last_below + 1] - u[last_below])
    crossings = times[last_below] + frac * dt
    if crossings.size < 2:
        return Cycles(crossings, empty, empty, window)
    starts = last_below + 1
    swings = np.maximum.reduceat(smooth, starts)[:-1] - np.minimum.reduceat(smooth, starts)[:-1]
    return Cycles(crossings, np.diff(crossings), swings, window)
