"""Right-hand side and analytic Jacobian of the four-variable model (paper, section 3).

State vector ``y = (n, m, s_L, s_R)``: ``n``, ``m`` are the fractions of small and
big discs in box L (dimensionless, in [0, 1]); ``s_L``, ``s_R`` the formal
segregation variables.  Time is the model's own dimensionless time.

Escape rate ``F(n, m) = exp(-(n**2 + R m**2) / A)``, and (default
``variant="relaxation"``, docs/model.md)::

    dn/dt   = -n F(n,m) (1 - s_L) + (1-n) F(1-n,1-m) (1 - s_R)
    dm/dt   = -m F(n,m) (1 + s_L) + (1-m) F(1-n,1-m) (1 + s_R)
    ds_L/dt = lam (n m - s_L)
    ds_R/dt = lam ((1-n)(1-m) - s_R)

``variant="printed"`` is the sign printed in the paper, ``ds_L/dt = -lam (n m - s_L)``
(and the same for ``s_R``): ``s_L + s_R`` then grows like ``exp(lam t)`` and the
symmetric state is never stable.  It is offered only under that explicit name.

All functions are vectorised: ``y`` has shape ``(..., 4)`` and the parameters
``A``, ``R``, ``lam`` broadcast against ``y[..., 0]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.errors import UserInputError

#: Names of the model variants; ``"relaxation"`` is the model.
VARIANTS = ("relaxation", "printed")
#: Names of the state components, in order.
STATE_NAMES = ("n", "m", "s_L", "s_R")
#: The symmetric fixed point, a fixed point for every ``A``, ``R``, ``lam``, variant.
SYMMETRIC_STATE = np.array([0.5, 0.5, 0.25, 0.25])


def _check_number(name: str, value: object, *, low: float, strict: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise UserInputError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (value <= low if strict else value < low):
        allowed = f"> {low:g}" if strict else f">= {low:g}"
        raise UserInputError(f"{name} must be a finite number {allowed}, got {value!r}")
    return value


@dataclass(frozen=True)
class ModelParams:
    """Parameters of the four-variable model, validated on construction.

    Parameters
    ----------
    A : float
        Energy-input parameter of the escape rate ``exp(-(n^2 + R m^2)/A)``, > 0.
    R : float
        Cross-section ratio weighting the big discs, >= 0.
    lam : float
        Relaxation rate of the segregation variables, > 0.
    variant : {"relaxation", "printed"}
        ``"relaxation"`` (default): ``ds_L/dt = +lam (n m - s_L)``, the corrected
        model.  ``"printed"``: the paper's printed sign ``-lam (n m - s_L)``.
    """

    A: float
    R: float = 3.0
    lam: float = 0.1
    variant: str = "relaxation"

    def __post_init__(self) -> None:
        object.__setattr__(self, "A", _check_number("A", self.A, low=0.0, strict=True))
        object.__setattr__(self, "R", _check_number("R", self.R, low=0.0, strict=False))
        object.__setattr__(self, "lam", _check_number("lam", self.lam, low=0.0, strict=True))
        if self.variant not in VARIANTS:
            raise UserInputError(f"variant must be one of {VARIANTS}, got {self.variant!r}")

    @property
    def relaxation_sign(self) -> float:
        """+1 for the relaxation form, -1 for the printed form."""
        return 1.0 if self.variant == "relaxation" else -1.0

    def replace(self, **changes: Any) -> ModelParams:
        """A copy with some fields changed (validated again)."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, object]:
        return {"A": self.A, "R": self.R, "lam": self.lam, "variant": self.variant}


def escape_rate(n: ArrayLike, m: ArrayLike, A: ArrayLike, R: ArrayLike) -> NDArray[np.float64]:
    """``F(n, m) = exp(-(n^2 + R m^2) / A)``, escape rate per disc (broadcasting)."""
    n = np.asarray(n, dtype=float)
    m = np.asarray(m, dtype=float)
    return np.exp(-(n * n + np.asarray(R) * m * m) / np.asarray(A))


def rhs_array(
    y: ArrayLike, A: ArrayLike, R: ArrayLike, lam: ArrayLike, sign: ArrayLike = 1.0
) -> NDArray[np.float64]:
    """Vector field ``dy/dt`` of the model.

    Parameters
    ----------
    y : array, shape (..., 4)
        States ``(n, m, s_L, s_R)``.
    A, R, lam : float or array broadcasting with ``y[..., 0]``
        Model parameters.
    sign : float or array
        ``+1`` relaxation form, ``-1`` printed form.

    Returns
    -------
    array, shape (..., 4)
    """
    y = np.asarray(y, dtype=float)
    n, m, sl, sr = y[..., 0], y[..., 1], y[..., 2], y[..., 3]
    f_left = escape_rate(n, m, A, R)
    f_right = escape_rate(1.0 - n, 1.0 - m, A, R)
    out = np.empty(np.broadcast_shapes(y.shape, np.shape(n * np.asarray(A) * R * lam) + (4,)))
    out[..., 0] = -n * f_left * (1.0 - sl) + (1.0 - n) * f_right * (1.0 - sr)
    out[..., 1] = -m * f_left * (1.0 + sl) + (1.0 - m) * f_right * (1.0 + sr)
    rate = np.asarray(sign, dtype=float) * np.asarray(lam, dtype=float)
    out[..., 2] = rate * (n * m - sl)
    out[..., 3] = rate * ((1.0 - n) * (1.0 - m) - sr)
    return out


def jacobian_array(
    y: ArrayLike, A: ArrayLike, R: ArrayLike, lam: ArrayLike, sign: ArrayLike = 1.0
) -> NDArray[np.float64]:
    """Analytic Jacobian ``d(dy/dt)/dy``.

    Parameters
    ----------
    y : array, shape (..., 4)
    A, R, lam, sign : as in [`rhs_array`][granular_clock.model.equations.rhs_array]

    Returns
    -------
    array, shape (..., 4, 4)
        ``J[..., i, j] = d f_i / d y_j``.
    """
    y = np.asarray(y, dtype=float)
    A = np.asarray(A, dtype=float)
    R = np.asarray(R, dtype=float)
    n, m, sl, sr = y[..., 0], y[..., 1], y[..., 2], y[..., 3]
    u, v = 1.0 - n, 1.0 - m
    fl = escape_rate(n, m, A, R)
    fr = escape_rate(u, v, A, R)
    # dF/dn = -2 n F / A, dF/dm = -2 R m F / A; for F(1-n, 1-m) the chain rule flips signs.
    fl_n, fl_m = -2.0 * n * fl / A, -2.0 * R * m * fl / A
    fr_n, fr_m = 2.0 * u * fr / A, 2.0 * R * v * fr / A
    shape = np.broadcast_shapes(y.shape[:-1], np.shape(n * A * R * lam))
    J = np.zeros(shape + (4, 4))
    J[..., 0, 0] = (-fl - n * fl_n) * (1.0 - sl) + (-fr + u * fr_n) * (1.0 - sr)
    J[..., 0, 1] = -n * fl_m * (1.0 - sl) + u * fr_m * (1.0 - sr)
    J[..., 0, 2] = n * fl
    J[..., 0, 3] = -u * fr
    J[..., 1, 0] = -m * fl_n * (1.0 + sl) + v * fr_n * (1.0 + sr)
    J[..., 1, 1] = (-fl - m * fl_m) * (1.0 + sl) + (-fr + v * fr_m) * (1.0 + sr)
    J[..., 1, 2] = -m * fl
    J[..., 1, 3] = v * fr
    sl_ = np.asarray(sign, dtype=float) * np.asarray(lam, dtype=float)
    J[..., 2, 0] = sl_ * m
    J[..., 2, 1] = sl_ * n
    J[..., 2, 2] = -sl_
    J[..., 3, 0] = -sl_ * v
    J[..., 3, 1] = -sl_ * u
    J[..., 3, 3] = -sl_
    return J


def rhs(y: ArrayLike, params: ModelParams) -> NDArray[np.float64]:
    """``dy/dt`` at ``y`` (shape ``(..., 4)``) for ``params``."""
    return rhs_array(y, params.A, params.R, params.lam, params.relaxation_sign)


def jacobian(y: ArrayLike, params: ModelParams) -> NDArray[np.float64]:
    """Analytic Jacobian at ``y`` (shape ``(..., 4)`` -> ``(..., 4, 4)``)."""
    return jacobian_array(y, params.A, params.R, params.lam, params.relaxation_sign)


def symmetric_reduced_matrix(
    A: ArrayLike, R: ArrayLike, lam: ArrayLike, sign: float = 1.0
) -> NDArray[np.float64]:
    """Jacobian at the symmetric state restricted to the antisymmetric subspace.

    At ``(1/2, 1/2, 1/4, 1/4)`` the perturbation ``s_L + s_R`` decouples with
    eigenvalue ``-sign*lam``; the other three eigenvalues are those of this 3x3
    matrix acting on ``(dn, dm, ds_L - ds_R)``::

        [[ 3/4 F0 (1/A - 2),  3/4 R F0 / A,       F0/2 ],
         [ 5/4 F0 / A,        5/4 F0 (R/A - 2),  -F0/2 ],
         [ sign lam,          sign lam,          -sign lam ]]

    with ``F0 = exp(-(1 + R) / (4 A))``.

    Returns
    -------
    array, shape (..., 3, 3)
    """
    A = np.asarray(A, dtype=float)
    R = np.asarray(R, dtype=float)
    lam = np.asarray(lam, dtype=float)
    shape = np.broadcast_shapes(A.shape, R.shape, lam.shape)
    f0 = np.exp(-(1.0 + R) / (4.0 * A))
    M = np.zeros(shape + (3, 3))
    M[..., 0, 0] = 0.75 * f0 * (1.0 / A - 2.0)
    M[..., 0, 1] = 0.75 * R * f0 / A
    M[..., 0, 2] = 0.5 * f0
    M[..., 1, 0] = 1.25 * f0 / A
    M[..., 1, 1] = 1.25 * f0 * (R / A - 2.0)
    M[..., 1, 2] = -0.5 * f0
    M[..., 2, 0] = sign * lam
    M[..., 2, 1] = sign * lam
    M[..., 2, 2] = -sign * lam
    return M


def symmetric_characteristic_coefficients(
    A: ArrayLike, R: ArrayLike, lam: ArrayLike, sign: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Coefficients ``(c1, c2, c3)`` of ``mu^3 + c1 mu^2 + c2 mu + c3`` for the 3x3 block.

    Routh--Hurwitz: all three roots have negative real part iff ``c1 > 0``,
    ``c3 > 0`` and ``c1 c2 > c3``.  A Hopf point of the symmetric state is where
    ``c1 c2 = c3`` with ``c2 > 0`` (then ``omega = sqrt(c2)``); a steady
    (pitchfork) bifurcation is where ``c3 = 0``.
    """
    M = symmetric_reduced_matrix(A, R, lam, sign)
    c1 = -np.trace(M, axis1=-2, axis2=-1)
    minors = (
        M[..., 0, 0] * M[..., 1, 1]
        - M[..., 0, 1] * M[..., 1, 0]
        + M[..., 0, 0] * M[..., 2, 2]
        - M[..., 0, 2] * M[..., 2, 0]
        + M[..., 1, 1] * M[..., 2, 2]
        - M[..., 1, 2] * M[..., 2, 1]
    )
    c3 = -np.linalg.det(M)
    return c1, minors, c3
