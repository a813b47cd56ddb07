"""Fixed points of the four-variable model and their linear stability.

At a fixed point ``s_L = n m`` and ``s_R = (1-n)(1-m)`` (for both variants), so
the fixed points are the zeros of the two-variable *reduced* field
``g(n, m) = (dn/dt, dm/dt)`` evaluated there.
[`find_fixed_points`][granular_clock.model.fixed_points.find_fixed_points] runs a vectorised Newton
iteration on ``g`` from a grid of starts in ``(0, 1)^2``, keeps the converged, distinct roots and
classifies them with the eigenvalues of the full 4x4 analytic Jacobian.

The model is symmetric under ``(n, m, s_L, s_R) -> (1-n, 1-m, s_R, s_L)``
(exchange of the boxes): asymmetric fixed points come in mirror pairs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.model.equations import (
    SYMMETRIC_STATE,
    ModelParams,
    jacobian_array,
    rhs_array,
)

#: Distance in ``(n, m)`` below which a fixed point counts as the symmetric one.
SYMMETRIC_TOLERANCE = 1e-6


def full_state(nm: ArrayLike) -> NDArray[np.float64]:
    """Fixed-point state ``(n, m, n m, (1-n)(1-m))`` from ``(n, m)`` (shape ``(..., 2)``)."""
    nm = np.asarray(nm, dtype=float)
    n, m = nm[..., 0], nm[..., 1]
    return np.stack([n, m, n * m, (1.0 - n) * (1.0 - m)], axis=-1)


def reduced_residual(nm: ArrayLike, A: ArrayLike, R: ArrayLike) -> NDArray[np.float64]:
    """``g(n, m) = (dn/dt, dm/dt)`` on the slow manifold of fixed points, shape ``(..., 2)``.

    Independent of ``lam`` and of the variant (both vanish at a fixed point).
    """
    return rhs_array(full_state(nm), A, R, 1.0)[..., :2]


def reduced_jacobian(nm: ArrayLike, A: ArrayLike, R: ArrayLike) -> NDArray[np.float64]:
    """``dg/d(n, m)``, shape ``(..., 2, 2)`` (chain rule through ``s_L``, ``s_R``)."""
    nm = np.asarray(nm, dtype=float)
    n, m = nm[..., 0], nm[..., 1]
    J = jacobian_array(full_state(nm), A, R, 1.0)[..., :2, :]
    P = np.zeros(nm.shape[:-1] + (4, 2))
    P[..., 0, 0] = 1.0
    P[..., 1, 1] = 1.0
    P[..., 2, 0] = m
    P[..., 2, 1] = n
    P[..., 3, 0] = -(1.0 - m)
    P[..., 3, 1] = -(1.0 - n)
    return J @ P


def newton_reduced(
    nm0: ArrayLike, A: ArrayLike, R: ArrayLike, *, iterations: int = 60, tol: float = 1e-13
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Damped Newton iteration on ``g`` from many starts at once.

    Parameters
    ----------
    nm0 : array, shape (k, 2)
        Starting points.
    A, R : float or array, shape (k,)

    Returns
    -------
    roots : array, shape (k, 2)
    converged : bool array, shape (k,)
        ``|g| < tol`` and the root inside ``[0, 1]^2``.
    """
    x = np.array(nm0, dtype=float)
    for _ in range(iterations):
        g = reduced_residual(x, A, R)
        Jg = reduced_jacobian(x, A, R)
        det = Jg[..., 0, 0] * Jg[..., 1, 1] - Jg[..., 0, 1] * Jg[..., 1, 0]
        det = np.where(np.abs(det) < 1e-300, 1e-300, det)
        dx0 = (Jg[..., 1, 1] * g[..., 0] - Jg[..., 0, 1] * g[..., 1]) / det
        dx1 = (-Jg[..., 1, 0] * g[..., 0] + Jg[..., 0, 0] * g[..., 1]) / det
        step = np.stack([dx0, dx1], axis=-1)
        # Damp steps longer than 0.1 so a start cannot jump out of the unit square.
        size = np.linalg.norm(step, axis=-1, keepdims=True)
        step = np.where(size > 0.1, step * 0.1 / np.maximum(size, 1e-300), step)
        x = np.clip(x - step, -0.5, 1.5)
    res = np.linalg.norm(reduced_residual(x, A, R), axis=-1)
    inside = np.all((x >= -1e-12) & (x <= 1 + 1e-12), axis=-1)
    return x, (res < tol) & inside & np.all(np.isfinite(x), axis=-1)


@dataclass(frozen=True)
class FixedPoint:
    """One fixed point and its linear stability.

    Attributes
    ----------
    state : array, shape (4,)
        ``(n, m, s_L, s_R)``.
    eigenvalues : complex array, shape (4,)
        Eigenvalues of the analytic Jacobian, sorted by decreasing real part.
    kind : {"symmetric", "asymmetric"}
    """

    state: NDArray[np.float64]
    eigenvalues: NDArray[np.complex128]
    kind: str
    eigenvectors: NDArray[np.complex128] | None = field(repr=False, default=None)

    @property
    def n_unstable(self) -> int:
        """Number of eigenvalues with positive real part."""
        return int(np.sum(self.eigenvalues.real > 0))

    @property
    def stable(self) -> bool:
        return self.n_unstable == 0

    @property
    def stability(self) -> str:
        """``"stable"``, ``"saddle"`` (some but not all unstable) or ``"unstable"``."""
        k = self.n_unstable
        return "stable" if k == 0 else ("unstable" if k == 4 else "saddle")

    def to_dict(self) -> dict[str, object]:
        return {
            "kind": self.kind,
            "state": dict(zip(("n", "m", "s_L", "s_R"), map(float, self.state), strict=True)),
            "stability": self.stability,
            "n_unstable": self.n_unstable,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
        }


def eigen_sorted(J: NDArray[np.float64]) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Eigenvalues (decreasing real part, then imaginary part) and eigenvectors of ``J``."""
    w, V = np.linalg.eig(J)
    order = np.lexsort((-w.imag, -w.real))
    return w[order], V[:, order]


def classify_fixed_point(state: ArrayLike, params: ModelParams) -> FixedPoint:
    """Eigen-analysis of one fixed point ``state`` (shape (4,))."""
    state = np.asarray(state, dtype=float)
    J = jacobian_array(state, params.A, params.R, params.lam, params.relaxation_sign)
    w, V = eigen_sorted(J)
    symmetric = np.linalg.norm(state[:2] - 0.5) < SYMMETRIC_TOLERANCE
    return FixedPoint(state, w, "symmetric" if symmetric else "asymmetric", V)


def find_fixed_points(params: ModelParams, *, grid: int = 24) -> list[FixedPoint]:
    """All fixed points in ``[0, 1]^2`` (``(n, m)``), the symmetric one first.

    Parameters
    ----------
    params : ModelParams
    grid : int
        Newton is started from a ``grid x grid`` lattice in ``(0, 1)^2``.

    Returns
    -------
    list of FixedPoint
        The symmetric state, then the asymmetric ones sorted by ``n``.
    """
    ticks = (np.arange(grid) + 0.5) / grid
    starts = np.stack(np.meshgrid(ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 2)
    roots, ok = newton_reduced(starts, params.A, params.R)
    found: list[NDArray[np.float64]] = [SYMMETRIC_STATE[:2].copy()]
    for r in roots[ok]:
        if all(np.linalg.norm(r - f) > 1e-7 for f in found):
            found.append(r)
    asym = sorted(found[1:], key=lambda r: (r[0], r[1]))
    return [classify_fixed_point(full_state(r), params) for r in [found[0], *asym]]


def symmetric_fixed_point(params: ModelParams) -> FixedPoint:
    """The symmetric state ``(1/2, 1/2, 1/4, 1/4)`` with its eigenvalues."""
    return classify_fixed_point(SYMMETRIC_STATE, params)
