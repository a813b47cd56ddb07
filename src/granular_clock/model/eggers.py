"""One-component Eggers model (paper, section 3).

``dn/dt = -n F(n) + (1-n) F(1-n)`` with the escape rate ``F(n) = exp(-n^2 / A)``
(the two-component rate at ``m = 0``; the paper leaves ``F`` open, requiring only
that it decreases at large ``n``).  ``n = 1/2`` is always a fixed point, with
slope ``f'(1/2) = F(1/2) (1/A - 2)``: it is stable for ``A > 1/2`` and loses
stability in a (supercritical) pitchfork at ``A = 1/2``, where the two
asymmetric states ``n*`` and ``1 - n*`` appear.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.model.integrate import check_positive

#: Pitchfork point of the symmetric state: ``f'(1/2) = 0`` at ``A = 1/2``.
EGGERS_PITCHFORK_A = 0.5


def eggers_escape_rate(n: ArrayLike, A: float) -> NDArray[np.float64]:
    """``F(n) = exp(-n^2 / A)``."""
    n = np.asarray(n, dtype=float)
    return np.exp(-n * n / A)


def eggers_rhs(n: ArrayLike, A: float) -> NDArray[np.float64]:
    """``dn/dt = -n F(n) + (1-n) F(1-n)`` (vectorised over ``n``)."""
    n = np.asarray(n, dtype=float)
    return -n * eggers_escape_rate(n, A) + (1.0 - n) * eggers_escape_rate(1.0 - n, A)


def eggers_slope(n: ArrayLike, A: float) -> NDArray[np.float64]:
    """``d(dn/dt)/dn``; negative means a stable fixed point."""
    n = np.asarray(n, dtype=float)
    u = 1.0 - n
    return -eggers_escape_rate(n, A) * (1 - 2 * n * n / A) - eggers_escape_rate(u, A) * (
        1 - 2 * u * u / A
    )


def eggers_fixed_points(A: float, *, samples: int = 4001) -> list[tuple[float, float, bool]]:
    """Fixed points in ``[0, 1]``: ``(n, slope, stable)`` sorted by ``n``."""
    from scipy.optimize import brentq

    A = check_positive("A", A)
    grid = np.linspace(0.0, 1.0, samples)
    f = eggers_rhs(grid, A)
    roots = {0.5}
    for i in np.nonzero(f[:-1] * f[1:] < 0)[0]:
        roots.add(brentq(eggers_rhs, grid[i], grid[i + 1], args=(A,), xtol=1e-15))
    distinct: list[float] = []
    for r in sorted(roots):
        if not distinct or abs(r - distinct[-1]) > 1e-9:
            distinct.append(r)
    return [(r, float(eggers_slope(r, A)), bool(eggers_slope(r, A) < 0)) for r in distinct]
