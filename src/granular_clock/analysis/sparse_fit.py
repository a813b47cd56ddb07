"""Sparse regression of the occupancy and segregation time series (SINDy's
sequentially thresholded least squares, written out in numpy): a cross-check of
the rate laws that assumes no rate law at all.

Variables, all odd under the exchange of the two compartments:
``u = n - 1/2``, ``v = m - 1/2`` (fractions of each species in L) and
``w = (sigma_L - sigma_R) / 2`` (the difference of the segregation indices).
The exchange symmetry of the box makes the drift odd, so the library holds the
odd monomials up to degree 3: ``u, v, w`` and the ten cubic ones (a choice:
even terms would only fit noise in a symmetric box).

The drift is estimated by forward differences over a lag of ``window`` time
units, ``(x(t + window) - x(t)) / window`` regressed on the library at
``x(t)``: for a Markov process its expectation given ``x(t)`` is
``(expm(J window) - 1) x(t) / window`` in the linear part, without the bias a
central difference has (the past given the present is not the future), and the
eigenvalues of ``J`` follow from those of the fitted linear part ``K`` as
``log(1 + window mu_K) / window``.  A lag much longer than a sample lets the
drift stand above the finite-number noise of the increments.  The regression is made on columns
scaled to unit variance; the terms whose scaled coefficient is below
``threshold`` times the scaled coefficient of largest magnitude are dropped and
the rest refitted, ten times (STLSQ, Brunton, Proctor & Kutz 2016).

On a clean limit cycle the library is degenerate: ``u^2 + v^2`` is nearly
constant there, so a growth term ``a u`` and its saturation ``-c u (u^2 + v^2)``
cancel and are dropped together; the rotation (the period) is what such data
determine.  Noise spreads the states and lifts the degeneracy.

What is reported: the coefficients (of ``K``), the share of the drift's variance explained
(``r2``) and the eigenvalues of the linear part at the symmetric state (growth
rate, and period ``2 pi / Im`` where they are complex).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.errors import UserInputError

VARIABLES = ("u", "v", "w")


def library_terms(k: int = 3) -> list[tuple[int, ...]]:
    """The odd monomials of degree 1 and 3 in ``k`` variables (index tuples)."""
    terms: list[tuple[int, ...]] = [(i,) for i in range(k)]
    terms += list(itertools.combinations_with_replacement(range(k), 3))
    return terms


def term_name(term: tuple[int, ...]) -> str:
    return " ".join(VARIABLES[i] for i in term)


def _library(x: NDArray[np.float64], terms: list[tuple[int, ...]]) -> NDArray[np.float64]:
    return np.column_stack([np.prod(x[:, list(t)], axis=1) for t in terms])


def stlsq(theta: NDArray[np.float64], target: NDArray[np.float64], threshold: float,
          iterations: int = 10) -> NDArray[np.float64]:
    """Sequentially thresholded least squares of ``target`` [k, d] on the columns of
    ``theta`` [k, p] (scaled to unit variance inside); coefficients [p, d]."""
    scale = np.std(theta, axis=0)
    scale[scale == 0] = 1.0
    a = theta / scale
    coef = np.linalg.lstsq(a, target, rcond=None)[0]
    for _ in range(iterations):
        for j in range(target.shape[1]):
            big = np.abs(coef[:, j]) >= threshold * np.max(np.abs(coef[:, j]))
            coef[~big, j] = 0.0
            if np.any(big):
                coef[big, j] = np.linalg.lstsq(a[:, big], target[:, j], rcond=None)[0]
    return coef / scale[:, None]


def sparse_dynamics(t: ArrayLike, n_left: ArrayLike, sigma: ArrayLike | None = None, *,
                    window: float = 50.0, threshold: float = 0.1,
                    t_min: float | None = None) -> dict[str, Any]:
    """The sparse drift of ``(u, v[, w])`` from samples (module doc).

    Parameters
    ----------
    t : array_like [k]
        Uniform sample times.
    n_left : array_like [k, 2]
        Fractions of small and big discs in L.
    sigma : array_like [k, 2], optional
        Segregation index of L and R (NaN taken as 0); ``None``: ``u, v`` only.
    window : float
        Coarse-graining window, time units.
    threshold : float
        Relative threshold of STLSQ.
    t_min : float, optional
        Start of the part used.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(n_left, dtype=np.float64)[:, :2] - 0.5
    if sigma is not None:
        s = np.nan_to_num(np.asarray(sigma, dtype=np.float64), nan=0.0)
        x = np.column_stack([x, 0.5 * (s[:, 0] - s[:, 1])])
    keep = t >= (t[0] if t_min is None else t_min)
    t, x = t[keep], x[keep]
    if t.size < 3:
        raise UserInputError("a sparse fit needs at least 3 samples")
    dt = float(t[1] - t[0])
    lag = max(1, int(round(window / dt)))
    if x.shape[0] - lag < 10 * lag:
        raise UserInputError(f"a sparse fit needs a record of at least 11 lags of {window:g} "
                             f"time units, got {t.size} samples")
    step = lag * dt
    drift = (x[lag:] - x[:-lag]) / step
    state = x[:-lag]
    terms = library_terms(x.shape[1])
    theta = _library(state, terms)
    coef = stlsq(theta, drift, threshold)
    fitted = theta @ coef
    r2 = [float(1.0 - np.var(drift[:, j] - fitted[:, j]) / np.var(drift[:, j]))
          if np.var(drift[:, j]) > 0 else math.nan for j in range(drift.shape[1])]
    k = x.shape[1]
    linear = np.array([[coef[i, j] for i in range(k)] for j in range(k)])  # d x_j/dt
    # the regression gives (expm(J step) - 1) / step: the linear part's eigenvalues
    # mu give J's as log(1 + step mu) / step
    eig = np.log((1.0 + step * np.linalg.eigvals(linear)).astype(complex)) / step
    lead = eig[int(np.argmax(eig.real))]
    names = VARIABLES[:k]
    return {
        "variables": list(names), "window": step, "threshold": threshold,
        "coefficients": {f"d{names[j]}/dt": {term_name(tm): float(coef[i, j])
                                             for i, tm in enumerate(terms) if coef[i, j] != 0}
                         for j in range(k)},
        "r2": r2,
        "linear_eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
        "growth_rate": float(lead.real),
        "linear_period": (2 * math.pi / abs(float(lead.imag))
                          if abs(float(lead.imag)) > 0 else math.nan),
    }
