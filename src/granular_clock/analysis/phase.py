"""Phase lag between two species from their cross-spectrum at the clock frequency.

Sign convention: the lag of ``y`` behind ``x``.  If ``y(t) = x(t - d)``, the lag is
``+d``: positive means ``y`` (the big discs) lags ``x`` (the small discs).

Estimator: with ``C_xy(k)`` the biased cross-covariance
([`cross_covariance`][granular_clock.analysis.correlation.cross_covariance]) and the same Hann lag
window ``w`` as [`Spectrum`][granular_clock.analysis.spectrum.Spectrum],

    S_xy(f0) = sum_{|k| <= M} w(|k|) C_xy(k) exp(-2 pi i f0 k dt),

and ``y(t) = x(t - d)`` gives ``S_xy = S_xx exp(-2 pi i f0 d)``, so the lag in
cycles is ``-arg(S_xy(f0)) / (2 pi)``, wrapped to ``(-1/2, 1/2]``; in time units
it is that over ``f0``.

In the clock the two fractions move in opposition: small discs leave box L while
big discs enter it, ``m(t) - 1/2 ~ -(n(t - d) - 1/2)``.  The plain lag is then
near ``1/2``; ``PhaseLag.antiphase_cycles`` is the lag of ``1 - y`` behind ``x`` (plain lag minus
1/2, wrapped), which is ``d / P`` itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from granular_clock.analysis.correlation import cross_covariance
from granular_clock.analysis.signals import as_signal
from granular_clock.analysis.spectrum import lag_window
from granular_clock.errors import UserInputError


def wrap_cycles(value: float) -> float:
    """Wrap a phase in cycles to ``(-1/2, 1/2]``."""
    wrapped = value - math.floor(value + 0.5)
    return 0.5 if wrapped == -0.5 else wrapped


@dataclass(frozen=True)
class PhaseLag:
    """Lag of one signal behind another at frequency ``frequency``.

    Attributes
    ----------
    cycles : float
        Lag as a fraction of a period, in ``(-1/2, 1/2]``; > 0: ``y`` lags ``x``.
    time : float
        ``cycles / frequency``, time units.
    antiphase_cycles, antiphase_time : float
        The same for ``1 - y`` against ``x``.
    coherence : float
        ``|S_xy|^2 / (S_xx S_yy)`` at ``frequency``, in [0, 1]: how well the phase is
        defined (1 for two noiseless sinusoids).
    frequency : float
    """

    cycles: float
    time: float
    antiphase_cycles: float
    antiphase_time: float
    coherence: float
    frequency: float


def phase_lag(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    frequency: float,
    *,
    max_lag: float | None = None,
) -> PhaseLag:
    """Phase lag of ``y`` behind ``x`` at ``frequency``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times.
    x, y : array_like, shape (n,)
        Reference signal (small discs) and lagging signal (big discs).
    frequency : float
        Frequency ``f0`` at which the phase is taken (the spectral peak), > 0.
    max_lag : float or None
        Largest lag of the cross-covariance in time units; ``None``: a third of
        the record, as in [`Spectrum`][granular_clock.analysis.spectrum.Spectrum].

    Returns
    -------
    PhaseLag
    """
    t, xy, dt = as_signal(t, np.column_stack([np.asarray(x), np.asarray(y)]))
    if not (math.isfinite(frequency) and frequency > 0):
        raise UserInputError(f"frequency must be a positive number, got {frequency!r}")
    n = t.shape[0]
    lag = max(2, n // 3) if max_lag is None else int(round(max_lag / dt))
    if not 1 <= lag <= n - 1:
        raise UserInputError(f"max_lag must be between dt and the record length, got {max_lag}")
    window = lag_window(lag)
    weights = np.concatenate([window[:0:-1], window])
    k = np.arange(-lag, lag + 1)
    phasor = np.exp(-2j * np.pi * frequency * k * dt)

    def spectrum_at(a: np.ndarray, b: np.ndarray) -> complex:
        return complex(np.sum(weights * cross_covariance(a, b, lag) * phasor))

    s_xy = spectrum_at(xy[:, 0], xy[:, 1])
    s_xx = spectrum_at(xy[:, 0], xy[:, 0]).real
    s_yy = spectrum_at(xy[:, 1], xy[:, 1]).real
    coherence = abs(s_xy) ** 2 / (s_xx * s_yy) if s_xx > 0 and s_yy > 0 else math.nan
    cycles = wrap_cycles(-np.angle(s_xy) / (2 * np.pi)) if abs(s_xy) > 0 else math.nan
    anti = wrap_cycles(cycles - 0.5) if math.isfinite(cycles) else math.nan
    return PhaseLag(
        cycles=cycles,
        time=cycles / frequency,
        antiphase_cycles=anti,
        antiphase_time=anti / frequency,
        coherence=float(min(coherence, 1.0)),
        frequency=float(frequency),
    )
