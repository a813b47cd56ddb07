"""Helpers for the engine's physics tests: error bars of correlated time series and
hand-placed initial states (imported as ``md_helpers``; not a conftest, so the
name cannot clash with other test folders)."""

from __future__ import annotations

import numpy as np

from granular_clock.md.simulation import Simulation


def integrated_autocorrelation_time(series: np.ndarray) -> float:
    """Integrated autocorrelation time ``tau_int = 1/2 + sum_k rho(k)`` of a 1D series,
    in samples, with Sokal's self-consistent window (sum up to ``k < 5 tau_int``).

    ``N / (2 tau_int)`` is the number of independent samples in ``series``.
    """
    x = np.asarray(series, dtype=float)
    x = x - x.mean()
    n = x.shape[0]
    var = float(np.dot(x, x)) / n
    if var == 0.0:
        return 0.5
    # autocorrelation by FFT (zero padded: no wrap-around)
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / (n * var)
    tau = 0.5
    for k in range(1, n):
        tau += acf[k]
        if k >= 5.0 * tau:
            break
    return max(tau, 0.5)


def mean_and_error(series: np.ndarray, n_blocks: int = 20) -> tuple[float, float]:
    """Mean of a correlated series and its standard error by block averaging.

    The series is cut into ``n_blocks`` blocks; the error is the standard deviation
    of the block means over ``sqrt(n_blocks)``.  That is honest only if a block is
    much longer than the correlation time, which is asserted here (block length
    >= 5 ``tau_int``); a test that fails the assertion must run longer or sample
    less often, not trust a too-small error.
    """
    x = np.asarray(series, dtype=float)
    tau = integrated_autocorrelation_time(x)
    block = x.shape[0] // n_blocks
    assert block >= 5.0 * tau, (
        f"blocks of {block} samples are too short for a correlation time of "
        f"{tau:.1f} samples: the error bar would be too small"
    )
    means = x[: block * n_blocks].reshape(n_blocks, block).mean(axis=1)
    return float(x.mean()), float(means.std(ddof=1) / np.sqrt(n_blocks))


def set_discs(sim: Simulation, x, y, vx, vy, t: float = 0.0) -> None:
    """Replace the discs' state by the given positions and velocities at time ``t``
    and rebuild cells and events (:meth:`Simulation.set_discs`)."""
    sim.set_discs(x, y, vx, vy, t)




def python_version(kernel):
    """The pure-Python function behind a numba kernel (``kernel.py_func``), or the
    kernel itself when numba's compiler is off (``NUMBA_DISABLE_JIT=1``): the tests
    of the kernels' Python path then run in both settings."""
    return getattr(kernel, "py_func", kernel)
