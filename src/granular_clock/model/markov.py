"""The fitted rate law as the Markov process of the real disc numbers.

Two compartments (L = 0, R = 1) hold ``N_small`` and ``N_big`` discs between them.
Each disc of species ``a`` in a compartment leaves it at the per-disc rate
``law.rate(a, n, m, sigma)`` (simulation time units), ``n``, ``m`` the
compartment's fractions of all small and all big discs and ``sigma`` its vertical
segregation index.  ``sigma`` is not a count: it follows the segregation
dynamics `Segregation`, ``sigma = offset + slope s`` with ``s`` relaxing
as ``ds/dt = lam (n m - s)`` between events (the model's own form is
``offset = 0``, ``slope = 1 / beta``: ``s = beta sigma``).

`markov_run` is exact: between two escapes the state is constant and each
``s`` relaxes exponentially towards its compartment's ``n m``, so each rate
moves monotonically from its value now to its value at ``s = n m``; the larger
of the two bounds it until the next escape, and candidate events drawn at that
bound and accepted with probability ``rate / bound`` (thinning) are the escapes
of the process with its time-dependent rates.

`lna_spectrum` is the linear-noise (van Kampen) approximation around the
symmetric state ``n = m = 1/2``, ``s = 1/4``: the mean-field drift of the counts
divided by the disc numbers, its Jacobian ``J`` (central differences) and the
diffusion matrix ``B`` of the hops (``B_nn = r_small / N_small``, ``B_mm =
r_big / N_big`` at the symmetric state, zero for ``s``), so that the fluctuations
obey ``dxi = J xi dt + dW``, ``<dW dW^T> = B dt``, whose spectral matrix is
``S(omega) = (J - i omega)^-1 B (J^T + i omega)^-1``.  It applies where the
symmetric state is stable; the one-sided spectrum in frequency ``f`` on the
convention of `Spectrum` (``int_0^inf
P df = variance``) is ``P(f) = 2 S(2 pi f)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError


class RateLaw(Protocol):
    """What the Markov process needs of a rate law."""

    name: str

    def rate(self, species: int, n: float, m: float, sigma: float) -> float:
        """Escape rate per disc of ``species`` (0 small, 1 big), simulation time."""
        ...


@dataclass(frozen=True)
class Segregation:
    """``sigma = offset + slope s``, ``ds/dt = lam (n m - s)`` (``lam`` per simulation
    time unit; ``lam = 0``: ``s`` frozen at its start)."""

    lam: float
    offset: float = 0.0
    slope: float = 1.0

    def to_dict(self) -> dict[str, float]:
        return {"lam": self.lam, "offset": self.offset, "slope": self.slope}


def markov_run(law: RateLaw, segregation: Segregation | None, *,
               counts: tuple[int, int] = (500, 100), t_end: float = 20_000.0,
               sample_interval: float = 5.0, start: tuple[int, int] | None = None,
               seed: int = 0, record: bool = True,
               s_start: tuple[float, float] | None = None) -> dict[str, Any]:
    """One realisation of the Markov process of the disc numbers (module doc).

    Parameters
    ----------
    law : RateLaw
    segregation : Segregation or None
        ``None``: ``sigma = 0`` throughout.
    counts : (int, int)
        Small and big discs.
    t_end, sample_interval : float
        Length of the realisation and its sampling step (simulation time).
    start : (int, int), optional
        Small and big discs in L at ``t = 0`` (default: all small discs in L, all
        big ones in R, the paper's start).
    seed : int
    s_start : (float, float), optional
        ``s`` of L and R at ``t = 0`` (default: each compartment's ``n m``).
    record : bool
        Keep the escapes (``crossings``).

    Returns
    -------
    dict
        ``t`` [k], ``n_left`` [k, 2], ``occupancy`` [k, 2, 2] (species,
        compartment), ``sigma`` [k, 2], ``compartment_height`` [k, 2, 2] (mean
        heights whose segregation index is ``sigma``), ``crossings`` (``t, disc,
        species, from, to``; ``disc`` -1), ``totals`` and ``escapes``.
    """
    n_small, n_big = int(counts[0]), int(counts[1])
    if n_small < 1 or n_big < 1:
        raise UserInputError(f"counts must be two positive numbers, got {counts!r}")
    if not (math.isfinite(t_end) and t_end > 0):
        raise UserInputError(f"t_end must be a positive time, got {t_end!r}")
    if not (math.isfinite(sample_interval) and 0 < sample_interval <= t_end):
        raise UserInputError(f"sample_interval must be in (0, t_end], got {sample_interval!r}")
    left = [n_small, 0] if start is None else [int(start[0]), int(start[1])]
    if not (0 <= left[0] <= n_small and 0 <= left[1] <= n_big):
        raise UserInputError(f"start must be counts within {counts!r}, got {start!r}")
    totals = (n_small, n_big)
    rng = np.random.default_rng(seed)
    lam = 0.0 if segregation is None else float(segregation.lam)
    offset = 0.0 if segregation is None else float(segregation.offset)
    slope = 0.0 if segregation is None else float(segregation.slope)
    exp = math.exp
    rate = law.rate
    samples = np.arange(0.0, t_end + 1e-9, sample_interval)
    occ = np.empty((samples.size, 2, 2))
    sig = np.empty((samples.size, 2))
    rows_t: list[float] = []
    rows_w: list[int] = []
    block = 1 << 16
    gaps = rng.exponential(1.0, block)
    draws = rng.uniform(0.0, 1.0, block)
    used = 0
    escapes = 0

    def fractions() -> tuple[float, float, float, float]:
        n, m = left[0] / n_small, left[1] / n_big
        return n, m, 1.0 - n, 1.0 - m

    n, m, n_r, m_r = fractions()
    s = [n * m, n_r * m_r] if s_start is None else [float(s_start[0]), float(s_start[1])]
    t = 0.0
    k = 0

    def all_rates(sig_l: float, sig_r: float) -> tuple[float, float, float, float]:
        return (rate(0, n, m, sig_l) * left[0], rate(0, n_r, m_r, sig_r) * (n_small - left[0]),
                rate(1, n, m, sig_l) * left[1], rate(1, n_r, m_r, sig_r) * (n_big - left[1]))

    def bound_now() -> float:
        now = all_rates(offset + slope * s[0], offset + slope * s[1])
        if lam <= 0.0:
            return sum(now)
        later = all_rates(offset + slope * n * m, offset + slope * n_r * m_r)
        return sum(max(a, b) for a, b in zip(now, later, strict=True)) * (1.0 + 1e-12)

    bound = bound_now()
    while True:
        if used == block:
            gaps = rng.exponential(1.0, block)
            draws = rng.uniform(0.0, 1.0, block)
            used = 0
        t_next = t + (gaps[used] / bound if bound > 0 else math.inf)
        u = draws[used] * bound
        used += 1
        while k < samples.size and samples[k] <= min(t_next, t_end):
            if lam > 0.0:
                d = exp(-lam * (samples[k] - t))
                s[0] = n * m + (s[0] - n * m) * d
                s[1] = n_r * m_r + (s[1] - n_r * m_r) * d
            t = float(samples[k])
            occ[k] = ((n, n_r), (m, m_r))
            sig[k] = (offset + slope * s[0], offset + slope * s[1])
            k += 1
        if t_next > t_end:
            break
        if lam > 0.0:
            d = exp(-lam * (t_next - t))
            s[0] = n * m + (s[0] - n * m) * d
            s[1] = n_r * m_r + (s[1] - n_r * m_r) * d
        t = t_next
        rates = all_rates(offset + slope * s[0], offset + slope * s[1])
        if u >= rates[0] + rates[1] + rates[2] + rates[3]:
            continue
        which = 0
        while which < 3 and u >= rates[which]:
            u -= rates[which]
            which += 1
        species, comp = divmod(which, 2)
        left[species] += -1 if comp == 0 else 1
        escapes += 1
        if record:
            rows_t.append(t)
            rows_w.append(which)
        n, m, n_r, m_r = fractions()
        bound = bound_now()
    occupancy = occ[:k]
    sigma = np.clip(sig[:k], -0.999, 0.999)
    height = np.empty((k, 2, 2))
    height[:, 0, :] = 1.0
    height[:, 1, :] = (1.0 + sigma) / (1.0 - sigma)
    which_arr = np.asarray(rows_w, dtype=np.int64)
    comp_from = which_arr % 2
    crossings = {"t": np.asarray(rows_t, dtype=np.float64),
                 "disc": np.full(which_arr.size, -1, dtype=np.int64),
                 "species": which_arr // 2, "from": comp_from, "to": 1 - comp_from}
    return {"t": samples[:k], "n_left": occupancy[:, :, 0].copy(), "occupancy": occupancy,
            "sigma": sigma, "compartment_height": height, "crossings": crossings,
            "totals": np.array(totals, dtype=np.int64), "escapes": escapes}


# -- the linear-noise approximation ----------------------------------------------------
SYMMETRIC = np.array([0.5, 0.5, 0.25, 0.25])


def mean_field_drift(law: RateLaw, segregation: Segregation | None,
                     x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``d(n, m, s_L, s_R)/dt`` of the law's mean field (simulation time)."""
    n, m, s_l, s_r = (float(v) for v in x)
    lam = 0.0 if segregation is None else segregation.lam
    off = 0.0 if segregation is None else segregation.offset
    slope = 0.0 if segregation is None else segregation.slope
    sig_l, sig_r = off + slope * s_l, off + slope * s_r
    r = law.rate
    return np.array([
        -n * r(0, n, m, sig_l) + (1 - n) * r(0, 1 - n, 1 - m, sig_r),
        -m * r(1, n, m, sig_l) + (1 - m) * r(1, 1 - n, 1 - m, sig_r),
        lam * (n * m - s_l),
        lam * ((1 - n) * (1 - m) - s_r),
    ])


def jacobian(law: RateLaw, segregation: Segregation | None,
             x: NDArray[np.float64] = SYMMETRIC, h: float = 1e-6) -> NDArray[np.float64]:
    """Jacobian of `mean_field_drift` at ``x`` (central differences)."""
    out = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        out[:, j] = (mean_field_drift(law, segregation, x + e)
                     - mean_field_drift(law, segregation, x - e)) / (2 * h)
    return out


def lna_spectrum(law: RateLaw, segregation: Segregation | None, counts: tuple[int, int],
                 frequency: NDArray[np.float64],
                 sample_interval: float | None = None) -> dict[str, Any]:
    """The linear-noise spectra of ``n`` and ``m`` (fractions in L) around the
    symmetric state at ``frequency`` (cycles per time unit), module doc.

    With ``sample_interval`` the spectrum is that of the process sampled every
    ``sample_interval`` (aliasing included, exactly: the sampled autocovariance
    is ``expm(J k dt) C``, ``C`` the stationary covariance), the one a spectrum
    measured on samples estimates; without, the continuous-time one.

    Returns a dict: ``stable`` (all eigenvalues of ``J`` with negative real part;
    if not, no spectrum: ``power`` None), ``eigenvalues``, ``power`` [2, F]
    (one-sided, species 0 and 1), ``variance`` [2] (the stationary covariance's
    diagonal, from the Lyapunov equation), ``peak_period`` [2] (NaN where the
    spectrum has no maximum at ``f > 0``), ``quality_factor`` [2].
    """
    from scipy.linalg import solve_continuous_lyapunov

    J = jacobian(law, segregation)
    if segregation is None or segregation.lam <= 0:
        J = J[:2, :2]  # no segregation variable: the counts alone
    dim = J.shape[0]
    eig = np.linalg.eigvals(J)
    out: dict[str, Any] = {"stable": bool(np.all(eig.real < 0)), "eigenvalues": eig,
                           "power": None, "variance": None,
                           "peak_period": [math.nan, math.nan],
                           "quality_factor": [math.nan, math.nan]}
    if not out["stable"]:
        return out
    off = 0.0 if segregation is None else segregation.offset + segregation.slope * 0.25
    B = np.zeros((dim, dim))
    B[0, 0] = law.rate(0, 0.5, 0.5, off) / counts[0]
    B[1, 1] = law.rate(1, 0.5, 0.5, off) / counts[1]
    f = np.asarray(frequency, dtype=np.float64)
    cov = solve_continuous_lyapunov(J, -B)
    eye = np.eye(dim)
    power = np.empty((2, f.size))
    if sample_interval is None:
        for i, fi in enumerate(f):
            G = np.linalg.inv(J - 2j * math.pi * fi * eye)
            S = G @ B @ G.conj().T
            power[:, i] = 2.0 * S.real[[0, 1], [0, 1]]
    else:
        # the process sampled every dt: C(k dt) = expm(J k dt) cov, k >= 0, and
        # dt sum_k C(k dt) z^k = dt (1 - z expm(J dt))^-1 cov (z = exp(-2 pi i f dt))
        from scipy.linalg import expm

        dt = float(sample_interval)
        step = expm(J * dt)
        for i, fi in enumerate(f):
            z = np.exp(-2j * math.pi * fi * dt)
            half = np.linalg.solve(eye - z * step, cov)
            S = dt * (half + half.conj().T - cov)
            power[:, i] = 2.0 * S.real[[0, 1], [0, 1]]
    out["power"] = power
    out["variance"] = [float(cov[0, 0]), float(cov[1, 1])]
    # the peak of the exact curve: on a fine grid up to 4 times the largest
    # eigenvalue's modulus (in cycles per time unit: real eigenvalues set the scale
    # of a spectrum without oscillation)
    top = 4.0 * float(np.max(np.abs(eig))) / (2 * math.pi)
    grid = np.linspace(top / 4000, top, 4000)
    for a in range(2):
        p = np.empty(grid.size)
        for i, fi in enumerate(grid):
            G = np.linalg.inv(J - 2j * math.pi * fi * eye)
            p[i] = 2.0 * (G @ B @ G.conj().T).real[a, a]
        i0 = int(np.argmax(p))
        if 0 < i0 < grid.size - 1 and p[i0] > _zero_power(J, B, a):
            out["peak_period"][a] = 1.0 / grid[i0]
            half = p[i0] / 2
            lo = np.flatnonzero(p[:i0] < half)
            hi = np.flatnonzero(p[i0:] < half)
            if lo.size and hi.size:
                out["quality_factor"][a] = grid[i0] / (grid[i0 + hi[0]] - grid[lo[-1]])
    return out


def _zero_power(J: NDArray[np.float64], B: NDArray[np.float64], a: int) -> float:
    G = np.linalg.inv(J)
    return float(2.0 * (G @ B @ G.T)[a, a])
