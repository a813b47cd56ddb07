"""Phase diagram of the three regimes in the ``(R, A)`` plane (paper Fig. 3b).

Each grid point is integrated from the Fig. 1a start ``(1, 0, 0, 0)`` with a
fixed-step RK4 kernel (numba, parallel over points) and classified on the last
``window`` time units:

- **periodic** if ``n`` swings by more than ``swing_threshold`` peak-to-peak;
- else **homogeneous** if ``|<n> - 1/2| < centre_tolerance``;
- else **asymmetric**.

Where attractors coexist (e.g. just above the lower transition) the Fig. 1a
start decides.  Near a Hopf point the approach is slow and a thin band may be
misclassified; the analytic Hopf line of ``hopf_line`` is drawn over the regions for that reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.continuation import check_range, hopf_line
from granular_clock.model.equations import ModelParams
from granular_clock.model.integrate import DEFAULT_Y0
from granular_clock.model.kernels import rk4_grid_summary

REGIME_CODES = {"homogeneous": 0, "periodic": 1, "asymmetric": 2}


@dataclass(frozen=True)
class PhaseDiagram:
    """Regimes on an ``(R, A)`` grid.

    Attributes
    ----------
    R : array, shape (n_R,)
    A : array, shape (n_A,)
    regime : int array, shape (n_A, n_R)
        Codes of [`REGIME_CODES`][granular_clock.model.phase_diagram.REGIME_CODES] (0 homogeneous, 1
        periodic, 2 asymmetric).
    swing_n : array, shape (n_A, n_R)
        Peak-to-peak of ``n`` over the window.
    mean_n : array, shape (n_A, n_R)
    hopf_A : array, shape (n_R,)
        Analytic Hopf line (largest Hopf ``A`` of the symmetric state), ``nan`` if none.
    lam : float
    """

    R: NDArray[np.float64]
    A: NDArray[np.float64]
    regime: NDArray[np.int64]
    swing_n: NDArray[np.float64]
    mean_n: NDArray[np.float64]
    hopf_A: NDArray[np.float64]
    lam: float

    def fractions(self) -> dict[str, float]:
        return {k: float(np.mean(self.regime == v)) for k, v in REGIME_CODES.items()}

    def to_dict(self) -> dict[str, object]:
        return {
            "lam": self.lam,
            "R": self.R.tolist(),
            "A": self.A.tolist(),
            "regime_codes": REGIME_CODES,
            "regime": self.regime.tolist(),
            "hopf_A": [None if not np.isfinite(v) else float(v) for v in self.hopf_A],
            "fractions": self.fractions(),
        }


def phase_diagram(
    *, lam: float = 0.1, R_range: tuple[float, float] = (0.5, 6.0),
    A_range: tuple[float, float] = (0.8, 3.0), n_R: int = 100, n_A: int = 100,
    t_end: float = 3000.0, window: float = 1000.0, dt: float = 0.25,
    swing_threshold: float = 1e-3, centre_tolerance: float = 1e-3,
    variant: str = "relaxation",
) -> PhaseDiagram:
    """Classify the regimes on an ``n_A x n_R`` grid (see the module docstring).

    Parameters
    ----------
    lam : float
    R_range, A_range : (min, max)
        Ranges of ``R`` (>= 0) and ``A`` (> 0), ``min < max``.
    n_R, n_A : int
        Grid sizes (>= 2).
    t_end, window, dt : float
        Integration time, final measuring window (``window < t_end``), RK4 step.
    """
    ModelParams(A_range[0], R_range[0], lam, variant)  # validates A > 0, R >= 0, lam > 0
    check_range("R", *R_range)
    check_range("A", *A_range)
    for name, value in (("n_R", n_R), ("n_A", n_A)):
        if not isinstance(value, int) or value < 2:
            raise UserInputError(f"{name} must be an integer >= 2, got {value!r}")
    if not 0 < window < t_end or dt <= 0:
        raise UserInputError(f"need 0 < window < t_end and dt > 0, got window={window!r}, "
                             f"t_end={t_end!r}, dt={dt!r}")
    R = np.linspace(*R_range, n_R)
    A = np.linspace(*A_range, n_A)
    AA, RR = np.meshgrid(A, R, indexing="ij")
    n_steps = int(round(t_end / dt))
    n_window = int(round(window / dt))
    sign = ModelParams(A_range[0], R_range[0], lam, variant).relaxation_sign
    stats = rk4_grid_summary(np.array(DEFAULT_Y0), AA.ravel().copy(), RR.ravel().copy(),
                             float(lam), sign, float(dt), n_steps, n_window, 4)
    swing = (stats[:, 1] - stats[:, 0]).reshape(n_A, n_R)
    mean_n = stats[:, 4].reshape(n_A, n_R)
    regime = np.where(swing > swing_threshold, 1,
                      np.where(np.abs(mean_n - 0.5) < centre_tolerance, 0, 2))
    hopf = hopf_line(R, lam, A_range[0], A_range[1], samples=400)
    return PhaseDiagram(R, A, regime.astype(np.int64), swing, mean_n, hopf, float(lam))
