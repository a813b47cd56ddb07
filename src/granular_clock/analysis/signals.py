"""Validation of signals: a uniformly sampled time series ``t`` [n], ``n_left`` [n, S].

Every public function of [`granular_clock.analysis`][granular_clock.analysis] goes through
[`as_signal`][granular_clock.analysis.signals.as_signal], so bad input fails early with one clear
[`UserInputError`][granular_clock.errors.UserInputError] naming what was wrong.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.errors import UserInputError

#: Fewest samples a signal may have; below this no spectrum or cycle means anything.
MIN_SAMPLES = 16

#: Relative tolerance on the spacing of ``t`` for it to count as uniform.
UNIFORM_TOLERANCE = 1e-6


def as_signal(
    t: ArrayLike, values: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Check and convert a uniformly sampled signal.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, strictly increasing with constant spacing (relative
        tolerance ``UNIFORM_TOLERANCE``), in units of ``sqrt(sigma1/g)``.
    values : array_like, shape (n,) or (n, S)
        One column per species (a 1-D array is one species).

    Returns
    -------
    t : ndarray, shape (n,)
    values : ndarray, shape (n, S)
        Always 2-D, float64.
    dt : float
        Sampling interval.

    Raises
    ------
    UserInputError
        Wrong shapes, fewer than ``MIN_SAMPLES`` samples, non-finite values or a non-uniform time
        grid.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(values, dtype=np.float64)
    if t.ndim != 1:
        raise UserInputError(f"t must be a 1-D array of sample times, got shape {t.shape}")
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise UserInputError(f"the signal must have shape (n,) or (n, S), got {x.shape}")
    if x.shape[0] != t.shape[0]:
        raise UserInputError(
            f"t has {t.shape[0]} samples but the signal has {x.shape[0]} rows"
        )
    if t.shape[0] < MIN_SAMPLES:
        raise UserInputError(
            f"a signal needs at least {MIN_SAMPLES} samples, got {t.shape[0]}"
        )
    if not np.all(np.isfinite(t)) or not np.all(np.isfinite(x)):
        raise UserInputError("t and the signal must be finite (no NaN or inf)")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if dt <= 0 or np.max(np.abs(steps - dt)) > UNIFORM_TOLERANCE * max(dt, np.max(np.abs(t))):
        raise UserInputError(
            "t must be strictly increasing with a uniform spacing; got spacings from "
            f"{steps.min():.6g} to {steps.max():.6g}"
        )
    return t, x, dt
