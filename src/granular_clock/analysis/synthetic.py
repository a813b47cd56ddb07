"""Synthetic signals of known regime, with binomial noise (tests, demos, checks).

Each function returns ``n_left`` of shape (n, 2) (small, big) sampled at ``t``:
a noiseless ``n_true(t)`` is turned into counts ``Binomial(N_s, n_true) / N_s``,
the fluctuations of ``N_s`` independent discs each in box L with probability
``n_true`` (standard deviation ``sqrt(n (1 - n) / N_s)``: 0.022 for 500 discs,
0.05 for 100 at ``n = 1/2``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.errors import UserInputError

#: The paper's composition.
PAPER_COUNTS = (500, 100)


def binomial_fractions(
    n_true: ArrayLike, counts: tuple[int, ...], rng: np.random.Generator
) -> NDArray[np.float64]:
    """Fractions ``Binomial(N_s, p) / N_s`` for ``p = n_true[:, s]`` clipped to [0, 1].

    Parameters
    ----------
    n_true : array_like, shape (n, S)
    counts : tuple of int, length S
    rng : numpy Generator

    Returns
    -------
    ndarray, shape (n, S)
    """
    p = np.clip(np.asarray(n_true, dtype=np.float64), 0.0, 1.0)
    if p.ndim != 2 or p.shape[1] != len(counts):
        raise UserInputError(f"n_true must have shape (n, {len(counts)}), got {p.shape}")
    n = np.asarray(counts)
    return rng.binomial(n, p) / n


def wandering_phase(
    t: ArrayLike, period: float, wander: float, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Phase (radians) that grows by ``2 pi`` per cycle, each cycle of random length.

    Cycle durations are ``period * (1 + wander * xi)``, ``xi ~ N(0, 1)``, clipped
    to at least ``0.3 period``; the phase is linear within each cycle.

    Parameters
    ----------
    t : array_like, shape (n,)
    period : float
        Mean cycle duration (up to the clipping, negligible for ``wander <= 0.3``).
    wander : float
        Relative standard deviation of the cycle durations.
    rng : numpy Generator

    Returns
    -------
    ndarray, shape (n,)
    """
    t = np.asarray(t, dtype=np.float64)
    span = t[-1] - t[0]
    cycles = int(span / period * 1.5) + 10
    durations = period * np.clip(1.0 + wander * rng.standard_normal(cycles), 0.3, None)
    edges = t[0] + np.concatenate([[0.0], np.cumsum(durations)])
    index = np.searchsorted(edges, t, side="right") - 1
    return 2 * np.pi * (index + (t - edges[index]) / durations[index])


def clock_signal(
    t: ArrayLike,
    *,
    period: float,
    amplitudes: tuple[float, float] = (0.3, 0.35),
    lag_cycles: float = 0.1,
    wander: float = 0.2,
    counts: tuple[int, int] = PAPER_COUNTS,
    transient: float = 0.0,
    seed: int = 0,
) -> NDArray[np.float64]:
    """A noisy granular clock.

    ``n = 1/2 + a0 sin(phi)``, ``m = 1/2 - a1 sin(phi - 2 pi lag_cycles)``: the big
    discs move against the small ones, ``lag_cycles`` of a period late (so the
    antiphase lag of [`phase_lag`][granular_clock.analysis.phase.phase_lag] is ``lag_cycles``). With
    ``transient > 0`` the signal starts at the paper's Fig. 1a state ``(1, 0)`` and relaxes onto the
    oscillation as ``exp(-t / transient)``.

    Returns
    -------
    ndarray, shape (n, 2)
    """
    rng = np.random.default_rng(seed)
    t = np.asarray(t, dtype=np.float64)
    phi = wandering_phase(t, period, wander, rng)
    true = np.column_stack(
        [
            0.5 + amplitudes[0] * np.sin(phi),
            0.5 - amplitudes[1] * np.sin(phi - 2 * np.pi * lag_cycles),
        ]
    )
    return binomial_fractions(_from_fig1a(true, t, transient), counts, rng)


def _from_fig1a(true: NDArray[np.float64], t: NDArray[np.float64],
                transient: float) -> NDArray[np.float64]:
    """``true`` (shape (n, 2)) relaxing from the Fig. 1a state ``(1, 0)`` at ``t[0]``
    as ``exp(-(t - t[0]) / transient)``; unchanged if ``transient <= 0``."""
    if transient <= 0:
        return true
    decay = np.exp(-(t - t[0]) / transient)[:, None]
    return true + (np.array([1.0, 0.0]) - true[0]) * decay


def homogeneous_signal(
    t: ArrayLike, *, counts: tuple[int, int] = PAPER_COUNTS, transient: float = 0.0,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Binomial noise around 1/2, optionally relaxing from ``(1, 0)`` first.

    Returns
    -------
    ndarray, shape (n, 2)
    """
    rng = np.random.default_rng(seed)
    t = np.asarray(t, dtype=np.float64)
    true = np.full((t.size, 2), 0.5)
    return binomial_fractions(_from_fig1a(true, t, transient), counts, rng)


def asymmetric_signal(
    t: ArrayLike, *, levels: tuple[float, float] = (0.35, 0.9),
    counts: tuple[int, int] = PAPER_COUNTS, transient: float = 0.0, seed: int = 0,
) -> NDArray[np.float64]:
    """Binomial noise around a fixed asymmetric state (box L rich in big discs).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    rng = np.random.default_rng(seed)
    t = np.asarray(t, dtype=np.float64)
    true = np.broadcast_to(np.asarray(levels, dtype=np.float64), (t.size, 2)).copy()
    return binomial_fractions(_from_fig1a(true, t, transient), counts, rng)


def telegraph_signal(
    t: ArrayLike, *, levels: tuple[float, float] = (0.35, 0.9), mean_residence: float,
    switch_time: float = 0.0, counts: tuple[int, int] = PAPER_COUNTS, seed: int = 0,
) -> NDArray[np.float64]:
    """Intermittent switching between ``levels`` and its mirror ``1 - levels``.

    Residence times are exponential with mean ``mean_residence``; each switch is a
    ``tanh`` ramp of duration ``switch_time``.

    Returns
    -------
    ndarray, shape (n, 2)
    """
    rng = np.random.default_rng(seed)
    t = np.asarray(t, dtype=np.float64)
    span = t[-1] - t[0]
    count = int(3 * span / mean_residence) + 10
    switches = t[0] + np.cumsum(rng.exponential(mean_residence, count))
    switches = switches[switches < t[-1]]
    # state(t) = +1 in `levels`, -1 in the mirror; switch i changes it by -2 (i even)
    # or +2 (i odd), each as a smooth step
    steps = np.where(np.arange(switches.size) % 2 == 0, -2.0, 2.0)
    if switch_time > 0:
        shape = 0.5 * (1.0 + np.tanh((t[:, None] - switches[None, :]) / (0.5 * switch_time)))
    else:
        shape = (t[:, None] >= switches[None, :]).astype(np.float64)
    state = 1.0 + shape @ steps
    offset = np.asarray(levels, dtype=np.float64) - 0.5
    true = 0.5 + state[:, None] * offset[None, :]
    return binomial_fractions(true, counts, rng)


def model_crossings(
    A: float, R: float, k0: float, lam: float | None = None, *,
    counts: tuple[int, int] = (100, 20), t_end: float = 10_000.0,
    sample_interval: float = 1.0, sigma_noise: float = 0.0, seed: int = 0,
    start: tuple[int, int] | None = None,
) -> dict[str, object]:
    """Crossings and samples of two compartments whose discs escape at the model's
    rates: a small disc leaves its compartment at ``k0 F(n, m) (1 - s)``, a big
    one at ``k0 F(n, m) (1 + s)`` (``n, m`` the compartment's fractions of each
    species), ``s`` relaxing as ``ds/dt = lam k0 (n m - s)`` (``lam`` in model
    time; ``None``: ``s = 0``).  Exact: events by thinning a Poisson process of
    rate ``2 k0 N``, ``s`` by its exact relaxation between events.

    Returns a dict with ``t`` [k], ``occupancy`` and ``compartment_height``
    [k, 2, 2] (heights with ``(h_big - h_small) / (h_big + h_small) = s`` plus a
    Gaussian error of ``sigma_noise``: see
    [`granular_clock.analysis.fluxes`][granular_clock.analysis.fluxes]), ``crossings`` (``t, disc,
    species, from, to``; ``disc`` is -1) and ``totals``.
    """
    import math

    rng = np.random.default_rng(seed)
    n_small, n_big = int(counts[0]), int(counts[1])
    left_s, left_b = start if start is not None else (int(0.8 * n_small), int(0.3 * n_big))
    lam_sim = 0.0 if lam is None else float(lam) * k0
    bound = 2.0 * k0 * (n_small + n_big)
    # the random numbers in blocks (a Python loop over floats: ~1 us an event)
    gaps = iter(rng.exponential(1.0 / bound, 1 << 22))
    draws = iter(rng.uniform(0.0, bound, 1 << 22))
    samples = np.arange(0.0, t_end + 1e-9, sample_interval)
    n_samples = samples.size
    occ = np.empty((n_samples, 2, 2))
    sig = np.empty((n_samples, 2))
    rows: list[tuple[float, int, int]] = []
    exp = math.exp

    def state() -> tuple[float, float, float, float]:
        n, m = left_s / n_small, left_b / n_big
        return n, m, 1.0 - n, 1.0 - m

    n, m, n_r, m_r = state()
    s_l, s_r = (n * m, n_r * m_r) if lam is not None else (0.0, 0.0)
    t = 0.0
    k = 0
    while True:
        try:
            t_next = t + next(gaps)
            u = next(draws)
        except StopIteration:
            gaps = iter(rng.exponential(1.0 / bound, 1 << 22))
            draws = iter(rng.uniform(0.0, bound, 1 << 22))
            continue
        while k < n_samples and samples[k] <= t_next:
            if lam_sim > 0.0:
                decay = exp(-lam_sim * (samples[k] - t))
                s_l = n * m + (s_l - n * m) * decay
                s_r = n_r * m_r + (s_r - n_r * m_r) * decay
            t = float(samples[k])
            occ[k] = ((n, n_r), (m, m_r))
            sig[k] = (s_l, s_r)
            k += 1
        if t_next > t_end:
            break
        if lam_sim > 0.0:
            decay = exp(-lam_sim * (t_next - t))
            s_l = n * m + (s_l - n * m) * decay
            s_r = n_r * m_r + (s_r - n_r * m_r) * decay
        t = t_next
        f_l = k0 * exp(-(n * n + R * m * m) / A)
        f_r = k0 * exp(-(n_r * n_r + R * m_r * m_r) / A)
        rates = (f_l * max(1.0 - s_l, 0.0) * left_s,
                 f_r * max(1.0 - s_r, 0.0) * (n_small - left_s),
                 f_l * max(1.0 + s_l, 0.0) * left_b,
                 f_r * max(1.0 + s_r, 0.0) * (n_big - left_b))
        if u >= rates[0] + rates[1] + rates[2] + rates[3]:
            continue
        which = 0
        while u >= rates[which]:
            u -= rates[which]
            which += 1
        species, comp = divmod(which, 2)
        if species == 0:
            left_s += -1 if comp == 0 else 1
        else:
            left_b += -1 if comp == 0 else 1
        rows.append((t, species, comp))
        n, m, n_r, m_r = state()
    occupancy = occ[:k]
    segregation = np.clip(sig[:k] + sigma_noise * rng.standard_normal((k, 2)), -0.99, 0.99)
    height = np.empty((k, 2, 2))
    height[:, 0, :] = 1.0
    height[:, 1, :] = (1.0 + segregation) / (1.0 - segregation)
    record = np.array(rows, dtype=np.float64).reshape(-1, 3)
    comp_from = record[:, 2].astype(np.int64)
    crossings = {"t": record[:, 0], "disc": np.full(len(rows), -1, dtype=np.int64),
                 "species": record[:, 1].astype(np.int64), "from": comp_from,
                 "to": 1 - comp_from}
    return {"t": samples[:k], "occupancy": occupancy, "compartment_height": height,
            "crossings": crossings, "totals": np.array([n_small, n_big], dtype=np.int64)}
