"""The model with additive noise, many realisations at once.

Convention (Ito = Stratonovich for additive noise)::

    dX_i = f_i(X) dt + sqrt(2 D) dW_i

for each noisy component ``i`` (all four by default, or only ``n`` and ``m`` with
``noise_on="nm"``), ``W_i`` independent Wiener processes.  ``D`` has units of
(variable)^2 per unit time: a free component would diffuse with
``<dX^2> = 2 D t``.  States are not clipped to ``[0, 1]``: the escape rate is
defined for any real ``n``, ``m`` and for the small ``D`` of interest the
excursions outside are rare and short.

Integrator: stochastic Heun (predictor--corrector) with fixed step ``dt``,
strong order 1 for additive noise and second order in the drift, so that
``D = 0`` reproduces the deterministic trajectory to ``O(dt^2)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from granular_clock.errors import UserInputError
from granular_clock.model.equations import ModelParams
from granular_clock.model.integrate import ModelRun, check_positive, check_state
from granular_clock.model.kernels import heun_chunk

NOISE_TARGETS = {"all": (1.0, 1.0, 1.0, 1.0), "nm": (1.0, 1.0, 0.0, 0.0)}


def simulate_noisy(
    params: ModelParams,
    t_end: float,
    *,
    y0: ArrayLike | None = None,
    D: float = 1e-4,
    dt: float = 0.01,
    dt_sample: float = 0.5,
    seed: int | None = None,
    n_realisations: int = 1,
    noise_on: str = "all",
) -> ModelRun:
    """Stochastic Heun integration of ``n_realisations`` independent noisy runs.

    Parameters
    ----------
    params : ModelParams
    t_end : float
        Final time, > 0.
    y0 : array-like, shape (4,), optional
        Common initial state (default the Fig. 1a start ``(1, 0, 0, 0)``).
    D : float
        Noise strength, >= 0 (``dX = f dt + sqrt(2 D) dW``).
    dt : float
        Integration step, > 0; ``dt_sample`` is rounded to a multiple of it.
    dt_sample : float
        Output sampling step.
    seed : int, optional
        Seed of ``numpy.random.default_rng``.
    n_realisations : int
        Number of realisations (vectorised over the leading axis).
    noise_on : {"all", "nm"}

    Returns
    -------
    ModelRun
        ``.y`` shape ``(n_samples, 4)`` if ``n_realisations == 1`` else
        ``(n_realisations, n_samples, 4)``.
    """
    t_end = check_positive("t_end", t_end)
    D = check_positive("D", D, allow_zero=True)
    dt = check_positive("dt", dt)
    dt_sample = check_positive("dt_sample", dt_sample)
    if noise_on not in NOISE_TARGETS:
        raise UserInputError(f"noise_on must be one of {tuple(NOISE_TARGETS)}, got {noise_on!r}")
    if n_realisations < 1:
        raise UserInputError(f"n_realisations must be >= 1, got {n_realisations!r}")
    stride = max(1, int(round(dt_sample / dt)))
    dt = dt_sample / stride
    n_samples = int(np.floor(t_end / dt_sample + 1e-9)) + 1
    rng = np.random.default_rng(seed)
    weights = np.sqrt(2.0 * D * dt) * np.asarray(NOISE_TARGETS[noise_on])
    x = np.broadcast_to(check_state(y0), (n_realisations, 4)).copy()
    out = np.empty((n_realisations, n_samples, 4))
    out[:, 0] = x
    # Noise is drawn in numpy (seeded, reproducible) in chunks of whole samples and
    # consumed by the compiled Heun loop.
    samples_per_chunk = max(1, 200_000 // (stride * n_realisations))
    done = 1
    while done < n_samples:
        count = min(samples_per_chunk, n_samples - done)
        if D > 0:
            kicks = rng.standard_normal((count * stride, n_realisations, 4)) * weights
        else:
            kicks = np.zeros((count * stride, n_realisations, 4))
        heun_chunk(
            x, kicks, dt, stride, params.A, params.R, params.lam, params.relaxation_sign,
            out[:, done : done + count],
        )
        done += count
    t = np.arange(n_samples) * dt_sample
    y = out[0] if n_realisations == 1 else out
    return ModelRun(t.astype(np.float64), y, params, D, seed, {"dt": dt, "noise_on": noise_on})


def power_spectrum(
    signal: np.ndarray, dt: float, *, subtract_mean: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Power spectrum of a uniformly sampled signal (periodogram, = DFT of the autocorrelation).

    Parameters
    ----------
    signal : array, shape (n_samples,) or (n_realisations, n_samples)
        Several realisations are averaged.
    dt : float
        Sampling step.

    Returns
    -------
    omega : array, shape (n_samples // 2 + 1,)
        Angular frequencies ``2 pi k / (n dt)``.
    power : array, same shape
        ``|X(omega)|^2 dt / n`` averaged over realisations (Wiener--Khinchin: the
        Fourier transform of the sample autocorrelation).
    """
    x = np.atleast_2d(np.asarray(signal, dtype=float))
    if subtract_mean:
        x = x - x.mean(axis=-1, keepdims=True)
    n = x.shape[-1]
    X = np.fft.rfft(x * np.hanning(n), axis=-1)
    power = (np.abs(X) ** 2).mean(axis=0) * dt / n
    omega = 2 * np.pi * np.fft.rfftfreq(n, dt)
    return omega, power


def spectral_peaks(omega: np.ndarray, power: np.ndarray, *, n_peaks: int = 5,
                   min_ratio: float = 1e-4) -> list[dict[str, float]]:
    """Local maxima of ``power`` (largest first), at least ``min_ratio`` of the highest."""
    from scipy.signal import find_peaks

    idx, _ = find_peaks(power[1:])
    idx = idx + 1
    if idx.size == 0:
        return []
    idx = idx[np.argsort(-power[idx])]
    top = power[idx[0]]
    return [{"omega": float(omega[i]), "power": float(power[i]), "ratio": float(power[i] / top)}
            for i in idx[:n_peaks] if power[i] >= min_ratio * top]
