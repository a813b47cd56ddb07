"""Independent reference values of the model for the tests (imported as
``model_reference``; not a conftest, so the name cannot clash).

The model of docs/model.md written out again (:func:`field`), its symmetric
state's Jacobian by central differences and eigenvalues by numpy, the Hopf point
by bisection on the real part of the complex pair.  Nothing here calls
granular_clock, so a bug in the package cannot move these values.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

SYM = np.array([0.5, 0.5, 0.25, 0.25])
LAM = 0.1


def field(y: np.ndarray, A: float, R: float, lam: float = LAM) -> np.ndarray:
    """The four-variable model with the relaxation sign (docs/model.md), written anew."""
    n, m, sl, sr = y
    f_l = np.exp(-(n**2 + R * m**2) / A)
    f_r = np.exp(-((1 - n) ** 2 + R * (1 - m) ** 2) / A)
    return np.array([
        -n * f_l * (1 - sl) + (1 - n) * f_r * (1 - sr),
        -m * f_l * (1 + sl) + (1 - m) * f_r * (1 + sr),
        lam * (n * m - sl),
        lam * ((1 - n) * (1 - m) - sr),
    ])


def symmetric_eigenvalues(A: float, R: float) -> np.ndarray:
    """Eigenvalues of the central-difference Jacobian at the symmetric state.

    h = 1e-5: truncation O(h^2 f''') ~ 1e-10, round-off 1e-16/h ~ 1e-11.
    """
    h = 1e-5
    J = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        J[:, j] = (field(SYM + e, A, R) - field(SYM - e, A, R)) / (2 * h)
    return np.linalg.eigvals(J)


def oscillatory_growth(A: float, R: float) -> float:
    """Largest real part among the complex eigenvalues of the symmetric state (NaN if
    all four are real: below about A = 1.75 at R = 3 the pair splits into two real
    ones)."""
    w = symmetric_eigenvalues(A, R)
    complex_ = w[np.abs(w.imag) > 1e-6]
    return float(complex_.real.max()) if complex_.size else float("nan")


def real_growth(A: float, R: float) -> float:
    """Largest real part among the real eigenvalues of the symmetric state."""
    w = symmetric_eigenvalues(A, R)
    return float(w[np.abs(w.imag) <= 1e-6].real.max())


def _first_crossing_below(fun, A_start: float, step: float = 0.01) -> float:
    """Largest A below ``A_start`` where ``fun`` changes sign from < 0 (above) to > 0,
    refined by brentq to 1e-12."""
    A = A_start
    assert fun(A) < 0, "fun must be negative at the start of the scan"
    while A > step:
        below = fun(A - step)
        if below >= 0:  # NaN compares False: a vanished pair does not count
            return brentq(fun, A - step, A, xtol=1e-12)
        A -= step
    raise ValueError("no crossing found")


def hopf_point(R: float) -> tuple[float, float]:
    """(A_H, omega_H): scanning down from A = 3 (symmetric state stable), where it
    first loses stability, checked to be through a complex pair (R = 3: near 1.88)."""
    A_h = _first_crossing_below(lambda A: symmetric_eigenvalues(A, R).real.max(), 3.0)
    w = symmetric_eigenvalues(A_h, R)
    pair = w[np.argsort(np.abs(w.real))[:2]]
    assert np.all(np.abs(pair.imag) > 1e-3), f"not a Hopf point: {w}"
    return A_h, float(np.abs(pair.imag).max())


def pitchfork_point(R: float) -> float:
    """A_P: below the Hopf point, where a real eigenvalue of the symmetric state
    crosses zero (det J = 0; the asymmetric pair is born there, R = 3: near 1.69)."""
    A_h, _ = hopf_point(R)

    def det(A: float) -> float:
        return float(np.real(np.prod(symmetric_eigenvalues(A, R))))

    # above the pitchfork det J > 0 (two stable real modes times a complex pair or
    # two unstable real modes); one real mode through zero flips its sign
    sign = np.sign(det(A_h - 1e-3))
    return _first_crossing_below(lambda A: -sign * det(A), A_h - 1e-3)
