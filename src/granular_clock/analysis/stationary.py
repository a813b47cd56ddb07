"""The stationary part of a signal: where the initial transient ends.

Criterion (automatic, documented in ``docs/analysis.md``)
--------------------------------------------------------
The second half of the record is taken as the reference: a run must be long
enough for that half to be stationary.  For each species the reference band is the
central 98 % of its values there (the 1st to 99th percentile).  The transient of
that species ends at the first sample that falls inside its band; the stationary
part starts at the latest of these times over the species, but never earlier than
``min_fraction`` of the record (0.1) nor later than ``max_fraction`` (0.5).

From the paper's Fig. 1a start (all small discs in box L, all big in box R,
``n = 1, m = 0``) every regime first has to leave that extreme state; the
criterion cuts exactly that relaxation, and the lower bound ``min_fraction``
removes the early part in which the signal may still be inside the band but not
yet statistically settled.  A caller who knows better passes ``t_min``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.analysis.signals import MIN_SAMPLES, as_signal
from granular_clock.errors import UserInputError

#: Defaults of [`transient_end`][granular_clock.analysis.stationary.transient_end].
MIN_FRACTION = 0.1
MAX_FRACTION = 0.5
BAND_PERCENTILES = (1.0, 99.0)


def transient_end(
    t: ArrayLike,
    n_left: ArrayLike,
    *,
    min_fraction: float = MIN_FRACTION,
    max_fraction: float = MAX_FRACTION,
) -> float:
    """Time at which the initial transient is taken to end.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times.
    n_left : array_like, shape (n,) or (n, S)
        Fractions of each species in box L.
    min_fraction, max_fraction : float
        The result lies in ``t[0] + [min_fraction, max_fraction] * (t[-1] - t[0])``.

    Returns
    -------
    float
        The start ``t_min`` of the stationary part, in time units.
    """
    t, x, _ = as_signal(t, n_left)
    if not 0 <= min_fraction <= max_fraction < 1:
        raise UserInputError(
            "need 0 <= min_fraction <= max_fraction < 1, got "
            f"min_fraction={min_fraction}, max_fraction={max_fraction}"
        )
    n = t.shape[0]
    reference = x[n // 2 :]
    low, high = np.percentile(reference, BAND_PERCENTILES, axis=0)
    inside = (x >= low) & (x <= high)
    # first sample inside the band, per species (always exists: the band holds
    # 98 % of the second half)
    first_inside = np.argmax(inside, axis=0)
    start = int(first_inside.max())
    span = t[-1] - t[0]
    lower = t[0] + min_fraction * span
    upper = t[0] + max_fraction * span
    return float(np.clip(t[start], lower, upper))


def stationary_part(
    t: ArrayLike, n_left: ArrayLike, *, t_min: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """The samples with ``t >= t_min``.

    Parameters
    ----------
    t : array_like, shape (n,)
    n_left : array_like, shape (n,) or (n, S)
    t_min : float or None
        Start of the stationary part; ``None`` uses
        [`transient_end`][granular_clock.analysis.stationary.transient_end].

    Returns
    -------
    t : ndarray, shape (k,)
    n_left : ndarray, shape (k, S)
    t_min : float
        The start actually used.

    Raises
    ------
    UserInputError
        If fewer than ``MIN_SAMPLES`` samples remain after ``t_min``.
    """
    t_arr, x, _ = as_signal(t, n_left)
    if t_min is None:
        t_min = transient_end(t_arr, x)
    t_min = float(t_min)
    keep = t_arr >= t_min - 1e-9 * max(1.0, abs(t_min))
    if keep.sum() < MIN_SAMPLES:
        raise UserInputError(
            f"t_min = {t_min:g} leaves {int(keep.sum())} samples (the signal runs from "
            f"{t_arr[0]:g} to {t_arr[-1]:g}); at least {MIN_SAMPLES} are needed"
        )
    return t_arr[keep], x[keep], t_min
