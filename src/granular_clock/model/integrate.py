"""Deterministic integration of the model and the common entry point
[`simulate_model`][granular_clock.model.integrate.simulate_model].

The deterministic model is integrated by ``scipy.integrate.solve_ivp`` (default ``LSODA``, which
switches to a stiff BDF method using the analytic Jacobian when needed; ``Radau``/``BDF`` use it
always) with tight tolerances, and sampled on a uniform grid. With ``D > 0``
[`simulate_model`][granular_clock.model.integrate.simulate_model] hands over to
[`granular_clock.model.noise.simulate_noisy`][granular_clock.model.noise.simulate_noisy].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.equations import ModelParams, jacobian, rhs

#: Default start: the paper's Fig. 1a (all small discs in box L, all big in box R,
#: no segregation yet).
DEFAULT_Y0 = (1.0, 0.0, 0.0, 0.0)
METHODS = ("LSODA", "Radau", "BDF", "RK45", "DOP853")


@dataclass(frozen=True)
class ModelRun:
    """A sampled trajectory of the model.

    Attributes
    ----------
    t : array, shape (n_samples,)
        Sample times (model time units), uniform with step ``dt_sample``.
    y : array, shape (n_samples, 4) or (n_realisations, n_samples, 4)
        States ``(n, m, s_L, s_R)`` at ``t``; the leading axis only when more than
        one realisation was asked for.
    params : ModelParams
    D : float
        Noise strength (0 for the deterministic model).
    seed : int or None
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    params: ModelParams
    D: float = 0.0
    seed: int | None = None
    info: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> NDArray[np.float64]:
        """``n`` (fraction of small discs in box L), shape ``y.shape[:-1]``."""
        return self.y[..., 0]

    @property
    def m(self) -> NDArray[np.float64]:
        """``m`` (fraction of big discs in box L), shape ``y.shape[:-1]``."""
        return self.y[..., 1]


def check_positive(name: str, value: object, *, allow_zero: bool = False) -> float:
    """Validate a positive (or non-negative) finite number, else
    [`UserInputError`][granular_clock.errors.UserInputError]."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise UserInputError(f"{name} must be a number, got {value!r}")
    value = float(value)
    bad = value < 0 if allow_zero else value <= 0
    if not math.isfinite(value) or bad:
        allowed = ">= 0" if allow_zero else "> 0"
        raise UserInputError(f"{name} must be a finite number {allowed}, got {value!r}")
    return value


def check_state(y0: ArrayLike | None) -> NDArray[np.float64]:
    """Initial state as a float array of shape (4,) (default
    [`DEFAULT_Y0`][granular_clock.model.integrate.DEFAULT_Y0])."""
    if y0 is None:
        return np.array(DEFAULT_Y0, dtype=float)
    y = np.asarray(y0, dtype=float)
    if y.shape != (4,) or not np.all(np.isfinite(y)):
        raise UserInputError(f"y0 must be 4 finite numbers (n, m, s_L, s_R), got {y0!r}")
    return y


#: Most samples (times x realisations) a model run may hold: 4 float64 a sample,
#: so 3.2 GB; a larger request is refused before anything is allocated.
MAX_MODEL_SAMPLES = 100_000_000


def _check_size(t_end: float, dt_sample: float, n_realisations: int) -> None:
    try:
        samples = (float(t_end) / float(dt_sample) + 1.0) * n_realisations
    except (TypeError, ValueError, ZeroDivisionError):
        return  # the integrators report bad values by name
    if math.isfinite(samples) and samples <= MAX_MODEL_SAMPLES:
        return
    if not (float(t_end) > 0 and float(dt_sample) > 0):
        return
    raise UserInputError(
        f"t_end = {t_end:g} with dt_sample = {dt_sample:g} (x {n_realisations} "
        f"realisations) makes {samples:.3g} samples, {samples * 32 / 1e9:.3g} GB; at most "
        f"{MAX_MODEL_SAMPLES:.0e}: give a larger --dt-sample or a smaller --t-end"
    )


def integrate_deterministic(
    params: ModelParams,
    t_end: float,
    *,
    y0: ArrayLike | None = None,
    dt_sample: float = 0.5,
    method: str = "LSODA",
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> ModelRun:
    """Adaptive deterministic integration sampled every ``dt_sample``.

    Parameters
    ----------
    params : ModelParams
    t_end : float
        Final time, > 0.
    y0 : array-like, shape (4,), optional
        Initial state; default ``(1, 0, 0, 0)`` (paper Fig. 1a).
    dt_sample : float
        Output step; samples at ``0, dt_sample, ...`` up to ``t_end``.
    method : str
        A ``scipy.integrate.solve_ivp`` method; the implicit ones get the analytic Jacobian.
    rtol, atol : float
        Tolerances.
    """
    from scipy.integrate import solve_ivp

    t_end = check_positive("t_end", t_end)
    dt_sample = check_positive("dt_sample", dt_sample)
    if method not in METHODS:
        raise UserInputError(f"method must be one of {METHODS}, got {method!r}")
    y_start = check_state(y0)
    t = np.arange(0.0, t_end + 0.5 * dt_sample, dt_sample)
    t = t[t <= t_end * (1 + 1e-12)]
    kwargs = {} if method in ("RK45", "DOP853") else {"jac": lambda _t, y: jacobian(y, params)}
    sol = solve_ivp(
        lambda _t, y: rhs(y, params),
        (0.0, float(t[-1]) if t[-1] > 0 else t_end),
        y_start,
        method=method,
        t_eval=t,
        rtol=rtol,
        atol=atol,
        **kwargs,
    )
    if not sol.success:  # pragma: no cover - the model is smooth and bounded
        raise RuntimeError(f"integration failed: {sol.message}")
    return ModelRun(sol.t, sol.y.T.copy(), params, 0.0, None, {"nfev": int(sol.nfev)})


def simulate_model(
    params: ModelParams,
    t_end: float,
    *,
    y0: ArrayLike | None = None,
    dt_sample: float = 0.5,
    D: float = 0.0,
    seed: int | None = None,
    n_realisations: int = 1,
    dt: float = 0.01,
    noise_on: str = "all",
) -> ModelRun:
    """Integrate the model, deterministic (``D = 0``) or with additive noise.

    Parameters
    ----------
    params : ModelParams
    t_end : float
        Final time (model units), > 0.
    y0 : array-like, shape (4,), optional
        Initial state ``(n, m, s_L, s_R)``; default ``(1, 0, 0, 0)``, the paper's
        Fig. 1a start (small discs in L, big discs in R).
    dt_sample : float
        Output sampling step.
    D : float
        Noise strength, >= 0: ``dX = f(X) dt + sqrt(2 D) dW`` on each noisy
        component (see ``granular_clock.model.noise``). ``D = 0`` uses the adaptive deterministic
        integrator.
    seed : int, optional
        Seed of the noise (``numpy.random.default_rng``).
    n_realisations : int
        Independent realisations integrated at once (vectorised).
    dt : float
        Fixed step of the stochastic integrator (``D > 0`` only).
    noise_on : {"all", "nm"}
        Which components receive noise (``D > 0`` only).

    Returns
    -------
    ModelRun
        ``.t`` shape ``(n_samples,)``; ``.y`` shape ``(n_samples, 4)`` for one
        realisation, ``(n_realisations, n_samples, 4)`` for several.
    """
    D = check_positive("D", D, allow_zero=True)
    if isinstance(n_realisations, bool) or not isinstance(n_realisations, int | np.integer):
        raise UserInputError(f"n_realisations must be a positive integer, got {n_realisations!r}")
    if n_realisations < 1:
        raise UserInputError(f"n_realisations must be a positive integer, got {n_realisations!r}")
    _check_size(t_end, dt_sample, int(n_realisations))
    if D == 0.0:
        run = integrate_deterministic(params, t_end, y0=y0, dt_sample=dt_sample)
        if n_realisations == 1:
            return run
        y = np.broadcast_to(run.y, (n_realisations,) + run.y.shape).copy()
        return ModelRun(run.t, y, params, 0.0, seed, run.info)
    from granular_clock.model.noise import simulate_noisy

    return simulate_noisy(
        params,
        t_end,
        y0=y0,
        D=D,
        dt=dt,
        dt_sample=dt_sample,
        seed=seed,
        n_realisations=int(n_realisations),
        noise_on=noise_on,
    )
