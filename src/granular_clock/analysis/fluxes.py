"""Escape rates measured from a run's crossing record, and the model fitted to them.

The model (``docs/model.md``) lets each small disc of a compartment leave it at the
rate ``k0 F(n, m) (1 - s)`` and each big disc at ``k0 F(n, m) (1 + s)``, with
``F(n, m) = exp(-(n^2 + R m^2) / A)``, ``n`` and ``m`` the fractions of all small
and all big discs that are in the compartment, ``s`` its segregation variable
(relaxing towards ``n m`` at the rate ``lam``) and ``k0`` the rate unit (model time
= ``k0`` times simulation time).  Here every ingredient is measured:

*State of a compartment.*  Its counts of each species are exact and piecewise
constant: the crossing record replayed from the first sample
([`granular_clock.md.crossings`][granular_clock.md.crossings]).

*Vertical segregation index* of a compartment (``sigma``), from its species' mean
centre heights ``h_small``, ``h_big`` (the sampled ``compartment_height``)::

    sigma = (h_big - h_small) / (h_big + h_small)

It is 0 when both species ride at the same mean height, positive when the big
discs ride above the small ones (the Brazil-nut state that the model's ``s > 0``
stands for: it speeds the big discs' escape over the partition and slows the
small ones'), bounded by 1 in magnitude, and dimensionless, so that it compares
boxes of any height.  It is held from one sample to the next (NaN, then taken as
0, where a compartment holds none of a species).

*Escape rates.*  For a bin of states, the number of escapes of a species out of
compartments in that state divided by the exposure, the integral of the number
of discs of that species in such compartments over the time spent in the state:
the maximum-likelihood rate of a Poisson process, with the Poisson error
``sqrt(escapes) / exposure`` (the escapes of different discs are independent
given the state; a bin with no escape gets 0 and the one-sided 68 % bound
``1.15 / exposure`` as its error).

*The fit* maximises the likelihood of every escape at its exact state (no bins):
``log L = sum_escapes log rate - sum_species,compartments integral N rate dt``,
over ``A``, ``R``, ``k0`` and ``beta`` in ``s = beta sigma``.  ``lam`` follows
from the segregation index: the solution ``s(t)`` of ``ds/dt = lam (n m - s)``
driven by the measured ``n m`` is fitted to ``beta sigma(t)`` by least squares.
Uncertainties come from a bootstrap over blocks of time (``blocks`` contiguous
stretches, resampled with replacement and refitted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.md.crossings import concat_records, cumulative_counts

#: Error of a rate estimated from zero escapes: the one-sided 68 % upper bound of a
#: Poisson mean given no event, ``-ln(0.32) = 1.14``, rounded up.
ZERO_ESCAPE_ERROR = 1.15


@dataclass
class EscapeData:
    """The timeline of one or more runs, cut into intervals of constant state.

    Attributes
    ----------
    dt : ndarray [I]
        Length of each interval (simulation time units).
    counts : ndarray [I, S, K]
        Discs of each species in each compartment during the interval.
    sigma : ndarray [I, K]
        Segregation index of each compartment (0 where undefined).
    nm : ndarray [I, K]
        ``n m`` of each compartment (fractions of species 0 and 1).
    escape_interval, escape_species, escape_compartment : ndarray [E]
        For every crossing, the interval whose state it left, the disc's species
        and the compartment it left.
    totals : ndarray [S]
        Discs of each species.
    block : ndarray [I]
        The time block of each interval (for the bootstrap).
    run : ndarray [I]
        Which run each interval comes from.
    sample_t, sample_sigma, sample_nm, sample_run : ndarray
        The samples (times, ``sigma`` [k, K], ``n m`` [k, K], run index) the
        segregation fit uses.
    species_names : list of str
    duration : float
        Total time covered.
    """

    dt: NDArray[np.float64]
    counts: NDArray[np.int64]
    sigma: NDArray[np.float64]
    nm: NDArray[np.float64]
    escape_interval: NDArray[np.int64]
    escape_species: NDArray[np.int64]
    escape_compartment: NDArray[np.int64]
    totals: NDArray[np.int64]
    block: NDArray[np.int64]
    run: NDArray[np.int64]
    sample_t: NDArray[np.float64]
    sample_sigma: NDArray[np.float64]
    sample_nm: NDArray[np.float64]
    sample_run: NDArray[np.int64]
    sample_block: NDArray[np.int64]
    species_names: list[str] = field(default_factory=list)
    duration: float = 0.0

    @property
    def n_compartments(self) -> int:
        return int(self.counts.shape[2])

    @property
    def escapes(self) -> int:
        return int(self.escape_interval.shape[0])


def segregation_index(height: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(h_big - h_small) / (h_big + h_small)`` from mean heights ``[..., S, K]``
    (species 0 small, 1 big); NaN where either is undefined."""
    h = np.asarray(height, dtype=np.float64)
    small, big = h[..., 0, :], h[..., 1, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        return (big - small) / (big + small)


def timeline(t: NDArray[np.float64], occupancy: NDArray[np.float64],
             height: NDArray[np.float64] | None, crossings: dict[str, NDArray[Any]],
             totals: NDArray[np.int64], *, t_min: float = 0.0, blocks: int = 10,
             run: int = 0, species_names: list[str] | None = None) -> EscapeData:
    """[`EscapeData`][granular_clock.analysis.fluxes.EscapeData] of one run from its samples and
    crossing record.

    Parameters
    ----------
    t, occupancy, height : ndarray
        Sample times [k], ``occupancy`` [k, S, K] and ``compartment_height``
        [k, S, K] (``None``: no segregation index, ``sigma = 0``).
    crossings : dict
        The record (``t, species, from, to``), complete from ``t[0]`` on.
    totals : ndarray [S]
        Discs of each species.
    t_min : float
        Start of the part used (the transient before it is dropped).
    blocks : int
        Number of time blocks for the bootstrap.
    """
    t = np.asarray(t, dtype=np.float64)
    occupancy = np.asarray(occupancy, dtype=np.float64)
    totals = np.asarray(totals, dtype=np.int64)
    n_species, n_comp = occupancy.shape[1:]
    if n_species < 2:
        raise UserInputError("escape rates by (n, m) need two species (small and big)")
    start = np.rint(occupancy[0] * totals[:, None]).astype(np.int64)
    record = concat_records(crossings)
    keep = record["t"] > t[0]
    xt = record["t"][keep]
    xs, xf, xto = record["species"][keep], record["from"][keep], record["to"][keep]
    t_end = float(t[-1])
    inside = xt <= t_end
    xt, xs, xf, xto = xt[inside], xs[inside], xf[inside], xto[inside]
    # breakpoints: every crossing and every sample
    points = np.concatenate([xt, t])
    is_crossing = np.concatenate([np.ones(xt.size, bool), np.zeros(t.size, bool)])
    order = np.argsort(points, kind="stable")
    points, is_crossing = points[order], is_crossing[order]
    # counts after each crossing, carried to every breakpoint
    cumulative = cumulative_counts(start, {"species": xs, "from": xf, "to": xto})
    crossings_made = np.cumsum(is_crossing)  # crossings at or before each point
    # interval j: [points[j], points[j+1])
    lo, hi = points[:-1], points[1:]
    state = cumulative[crossings_made[:-1]]
    if height is not None:
        sig = segregation_index(np.asarray(height, dtype=np.float64))
    else:
        sig = np.zeros((t.size, n_comp))
    sample_of = np.clip(np.searchsorted(t, lo, side="right") - 1, 0, t.size - 1)
    sigma = np.nan_to_num(sig[sample_of], nan=0.0)
    fractions = state / totals[None, :, None]
    nm = fractions[:, 0, :] * fractions[:, 1, :]
    dt = hi - lo
    # escapes: crossing number q (1-based) happens at the point where
    # crossings_made first reaches q; the state it leaves is the interval before
    crossing_points = np.flatnonzero(is_crossing)
    escape_interval = crossing_points - 1
    # the part used: from t_min on
    used = lo >= max(t_min, float(t[0]))
    index = np.full(lo.size, -1, dtype=np.int64)
    index[used] = np.arange(int(used.sum()))
    valid = (escape_interval >= 0) & (index[np.maximum(escape_interval, 0)] >= 0)
    span_lo = max(t_min, float(t[0]))
    edges = np.linspace(span_lo, t_end, max(int(blocks), 1) + 1)
    block = np.clip(np.searchsorted(edges, lo[used], side="right") - 1, 0, max(blocks, 1) - 1)
    samples = t >= span_lo
    frac_s = np.asarray(occupancy[samples], dtype=np.float64)
    return EscapeData(
        dt=dt[used], counts=state[used], sigma=sigma[used], nm=nm[used],
        escape_interval=index[escape_interval[valid]],
        escape_species=xs[valid], escape_compartment=xf[valid], totals=totals,
        block=block.astype(np.int64), run=np.full(int(used.sum()), run, dtype=np.int64),
        sample_t=t[samples], sample_sigma=np.nan_to_num(sig[samples], nan=0.0),
        sample_nm=frac_s[:, 0, :] * frac_s[:, 1, :],
        sample_run=np.full(int(samples.sum()), run, dtype=np.int64),
        sample_block=np.clip(np.searchsorted(edges, t[samples], side="right") - 1, 0,
                             max(blocks, 1) - 1).astype(np.int64),
        species_names=list(species_names or [f"species {s}" for s in range(n_species)]),
        duration=float(dt[used].sum()),
    )


def join(datas: list[EscapeData]) -> EscapeData:
    """Several runs' timelines as one (blocks and runs kept apart)."""
    if not datas:
        raise UserInputError("no run to measure escape rates from")
    first = datas[0]
    for d in datas[1:]:
        if not np.array_equal(d.totals, first.totals) or d.n_compartments != first.n_compartments:
            raise UserInputError("runs of different disc numbers or compartments cannot be "
                                 "pooled into one escape-rate measurement")
    offset = np.cumsum([0] + [d.dt.size for d in datas[:-1]])
    block_offset = np.cumsum([0] + [int(d.block.max()) + 1 if d.block.size else 0
                                    for d in datas[:-1]])
    return EscapeData(
        dt=np.concatenate([d.dt for d in datas]),
        counts=np.concatenate([d.counts for d in datas]),
        sigma=np.concatenate([d.sigma for d in datas]),
        nm=np.concatenate([d.nm for d in datas]),
        escape_interval=np.concatenate([d.escape_interval + o
                                        for d, o in zip(datas, offset, strict=True)]),
        escape_species=np.concatenate([d.escape_species for d in datas]),
        escape_compartment=np.concatenate([d.escape_compartment for d in datas]),
        totals=first.totals,
        block=np.concatenate([d.block + b for d, b in zip(datas, block_offset, strict=True)]),
        run=np.concatenate([np.full(d.dt.size, k, dtype=np.int64) for k, d in enumerate(datas)]),
        sample_t=np.concatenate([d.sample_t for d in datas]),
        sample_sigma=np.concatenate([d.sample_sigma for d in datas]),
        sample_nm=np.concatenate([d.sample_nm for d in datas]),
        sample_run=np.concatenate([np.full(d.sample_t.size, k, dtype=np.int64)
                                   for k, d in enumerate(datas)]),
        sample_block=np.concatenate([d.sample_block + b
                                     for d, b in zip(datas, block_offset, strict=True)]),
        species_names=first.species_names, duration=float(sum(d.duration for d in datas)),
    )


def load_run(path: Any) -> tuple[Any, dict[str, NDArray[Any]]]:
    """A run file read once for the escape rates: its
    [`RunData`][granular_clock.io.runfile.RunData] (no snapshots) and crossing record;
    a file without a record is refused with one line."""
    from pathlib import Path

    from granular_clock.io import read_run
    from granular_clock.io.crossings import read_crossings

    path = Path(path)
    crossings = read_crossings(path)
    if crossings is None:
        raise UserInputError(
            f"{str(path)!r} has no crossing record (written before the record existed): "
            "run it again to measure escape rates")
    return read_run(path, load_snapshots=False), crossings


def run_escape_data(run: Any, *, t_min: float = 0.0, blocks: int = 10,
                    index: int = 0,
                    crossings: dict[str, NDArray[Any]] | None = None) -> EscapeData:
    """[`EscapeData`][granular_clock.analysis.fluxes.EscapeData] of a run (a
    [`RunResult`][granular_clock.md.run.RunResult], [`RunData`][granular_clock.io.runfile.RunData]
    with its ``crossings`` given, or a
    run file's path)."""
    from pathlib import Path

    if isinstance(run, str | Path):
        run, crossings = load_run(run)
    elif crossings is None:
        crossings = getattr(run, "crossings", None)
    if crossings is None:
        raise UserInputError("this run has no crossing record")
    ts = run.timeseries
    if "occupancy" not in ts:
        raise UserInputError("this run has no occupancy time series")
    config = run.config
    totals = np.array([s.count for s in config.species], dtype=np.int64)
    return timeline(ts["t"], ts["occupancy"], ts.get("compartment_height"), crossings,
                    totals, t_min=t_min, blocks=blocks, run=index,
                    species_names=[s.name for s in config.species])


# -- binned rates ------------------------------------------------------------------------
@dataclass
class RateTable:
    """Escape rates per disc by species and bin of ``(n, m)`` (and of ``sigma``).

    ``rate``, ``error``, ``escapes``, ``exposure``: arrays ``[S, nb, nb, ns]``
    (species, ``n`` bin, ``m`` bin, ``sigma`` bin); ``n_edges``, ``m_edges``,
    ``sigma_edges`` the bin edges; ``mean_n``, ``mean_m``, ``mean_sigma`` the
    exposure-weighted mean state in each bin (where the rate is best compared).
    """

    rate: NDArray[np.float64]
    error: NDArray[np.float64]
    escapes: NDArray[np.int64]
    exposure: NDArray[np.float64]
    n_edges: NDArray[np.float64]
    m_edges: NDArray[np.float64]
    sigma_edges: NDArray[np.float64]
    mean_n: NDArray[np.float64]
    mean_m: NDArray[np.float64]
    mean_sigma: NDArray[np.float64]
    species_names: list[str]

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"species": self.species_names,
                               "n_edges": self.n_edges.tolist(),
                               "m_edges": self.m_edges.tolist(),
                               "sigma_edges": self.sigma_edges.tolist()}
        for key in ("rate", "error", "exposure", "mean_n", "mean_m", "mean_sigma"):
            value = np.asarray(getattr(self, key), dtype=object)
            value[~np.isfinite(getattr(self, key))] = None  # JSON has no NaN
            out[key] = value.tolist()
        out["escapes"] = self.escapes.tolist()
        return out


def escape_rates(data: EscapeData, *, bins: int = 8, sigma_bins: int = 1,
                 compartment: int | None = None) -> RateTable:
    """Binned escape rates (see the module doc): every compartment pooled, or only
    ``compartment``."""
    if bins < 1 or sigma_bins < 1:
        raise UserInputError(f"bins and sigma_bins must be >= 1, got {bins}, {sigma_bins}")
    n_species = data.counts.shape[1]
    comps = (range(data.n_compartments) if compartment is None else [int(compartment)])
    if compartment is not None and not 0 <= compartment < data.n_compartments:
        raise UserInputError(f"compartment must be in 0..{data.n_compartments - 1}, "
                             f"got {compartment}")
    n_edges = np.linspace(0.0, 1.0, bins + 1)
    s_lo = float(np.min(data.sigma)) if data.sigma.size else 0.0
    s_hi = float(np.max(data.sigma)) if data.sigma.size else 0.0
    sigma_edges = (np.array([-1.0, 1.0]) if sigma_bins == 1
                   else np.linspace(s_lo, s_hi + 1e-12, sigma_bins + 1))
    shape = (n_species, bins, bins, sigma_bins)
    escapes = np.zeros(shape, dtype=np.int64)
    exposure = np.zeros(shape)
    sum_n, sum_m, sum_s = np.zeros(shape), np.zeros(shape), np.zeros(shape)

    def bin_of(values: NDArray[np.float64], edges: NDArray[np.float64]) -> NDArray[np.int64]:
        return np.clip(np.searchsorted(edges, values, side="right") - 1, 0,
                       edges.size - 2).astype(np.int64)

    fractions = data.counts / data.totals[None, :, None]
    for c in comps:
        n, m = fractions[:, 0, c], fractions[:, 1, c]
        bn, bm = bin_of(n, n_edges), bin_of(m, n_edges)
        bs = bin_of(data.sigma[:, c], sigma_edges)
        for s in range(n_species):
            w = data.counts[:, s, c] * data.dt
            where = (np.full(bn.shape, s), bn, bm, bs)
            np.add.at(exposure, where, w)
            np.add.at(sum_n, where, w * n)
            np.add.at(sum_m, where, w * m)
            np.add.at(sum_s, where, w * data.sigma[:, c])
        leave = data.escape_compartment == c
        q = data.escape_interval[leave]
        np.add.at(escapes, (data.escape_species[leave], bn[q], bm[q], bs[q]), 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(exposure > 0, escapes / exposure, np.nan)
        error = np.where(exposure > 0, np.where(escapes > 0, np.sqrt(escapes),
                                                ZERO_ESCAPE_ERROR) / exposure, np.nan)
        mean_n = np.where(exposure > 0, sum_n / exposure, np.nan)
        mean_m = np.where(exposure > 0, sum_m / exposure, np.nan)
        mean_s = np.where(exposure > 0, sum_s / exposure, np.nan)
    return RateTable(rate, error, escapes, exposure, n_edges, n_edges.copy(), sigma_edges,
                     mean_n, mean_m, mean_s, list(data.species_names))


# -- the fit -----------------------------------------------------------------------------
#: Search ranges of the fit: ``A`` from 0.05 to 20 (``log A``), ``R`` from 0 (the
#: model's range: ``R >= 0``) to 50; an estimate on a bound is reported as such.
LOG_A_BOUNDS = (math.log(0.05), math.log(20.0))
R_BOUNDS = (0.0, 50.0)
#: Sign of the segregation factor of each species: ``1 - s`` small, ``1 + s`` big.
SEGREGATION_SIGN = (-1.0, 1.0)
#: The segregation factor is kept above this (a rate cannot be negative).
FACTOR_FLOOR = 1e-6


def model_rate(n: NDArray[np.float64], m: NDArray[np.float64], s: NDArray[np.float64],
               species: int, A: float, R: float, k0: float) -> NDArray[np.float64]:
    """The model's escape rate per disc, ``k0 F(n, m) (1 -/+ s)`` (species 0: ``-``)."""
    factor = np.maximum(1.0 + SEGREGATION_SIGN[min(species, 1)] * s, FACTOR_FLOOR)
    return k0 * np.exp(-(n * n + R * m * m) / A) * factor


@dataclass
class _Sufficient:
    """What the likelihood needs of a (weighted) timeline: per visited compartment
    state ``(N_small, N_big)`` its fractions ``n, m`` [U] and, per species, the
    exposure ``E0`` [2, U] and its ``sigma``-weighted sum ``E1`` [2, U] (the
    expected number of escapes is linear in ``beta``); per escape its state's
    ``n, m``, its ``sigma``, its species' sign and weight."""

    n: NDArray[np.float64]
    m: NDArray[np.float64]
    e0: NDArray[np.float64]
    e1: NDArray[np.float64]
    qn: NDArray[np.float64]
    qm: NDArray[np.float64]
    qsigma: NDArray[np.float64]
    qsign: NDArray[np.float64]
    qweight: NDArray[np.float64]
    qn2: float
    qm2: float
    sigma_max: float


def _sufficient(data: EscapeData, w_interval: NDArray[np.float64]) -> _Sufficient:
    small, big = data.counts[:, 0, :], data.counts[:, 1, :]
    key = small * (int(data.totals[1]) + 1) + big  # [I, K]
    keys, inverse = np.unique(key.ravel(), return_inverse=True)
    inverse = inverse.reshape(key.shape)
    e0 = np.zeros((2, keys.size))
    e1 = np.zeros((2, keys.size))
    weight = (w_interval * data.dt)[:, None]
    for k, number in enumerate((small, big)):
        np.add.at(e0[k], inverse, weight * number)
        np.add.at(e1[k], inverse, weight * number * data.sigma)
    n = (keys // (int(data.totals[1]) + 1)) / data.totals[0]
    m = (keys % (int(data.totals[1]) + 1)) / data.totals[1]
    q, c, sp = data.escape_interval, data.escape_compartment, data.escape_species
    two = sp < 2
    q, c, sp = q[two], c[two], sp[two]
    # (over every interval, weighted or not: a rate stays positive everywhere)
    sigma_max = float(np.max(np.abs(data.sigma))) if data.sigma.size else 0.0
    qn, qm, qweight = small[q, c] / data.totals[0], big[q, c] / data.totals[1], w_interval[q]
    return _Sufficient(n=n, m=m, e0=e0, e1=e1, qn=qn, qm=qm, qsigma=data.sigma[q, c],
                       qsign=np.where(sp == 0, -1.0, 1.0), qweight=qweight,
                       qn2=float(np.sum(qweight * qn * qn)),
                       qm2=float(np.sum(qweight * qm * qm)), sigma_max=sigma_max)


def _profile_nll(theta: NDArray[np.float64], suf: _Sufficient
                 ) -> tuple[float, float, NDArray[np.float64]]:
    """The negative log-likelihood at ``(log A, R, beta)`` with ``k0`` at its best
    value (closed form: escapes over the expected escapes at ``k0 = 1``), that
    ``k0`` and the gradient.

    With ``W`` the escapes, ``E = sum_u F_u G_u`` the expected ones at ``k0 = 1``
    (``G_u = E0_small - beta E1_small + E0_big + beta E1_big``)::

        NLL = W - W log(W / E) + sum_q [(n_q^2 + R m_q^2) / A - log(1 -/+ beta sigma_q)]
    """
    log_a, R, beta = theta
    if abs(beta) * suf.sigma_max >= 1.0 - FACTOR_FLOOR:
        return math.inf, math.nan, np.zeros(3)  # a rate would turn negative
    A = math.exp(log_a)
    q2 = suf.n ** 2 + R * suf.m ** 2
    with np.errstate(over="ignore", invalid="ignore"):
        F = np.exp(-q2 / A)
    G = suf.e0[0] - beta * suf.e1[0] + suf.e0[1] + beta * suf.e1[1]
    FG = F * G
    expected = float(np.sum(FG))
    total = float(np.sum(suf.qweight))
    if not math.isfinite(expected) or expected <= 0.0 or total <= 0.0:
        return math.inf, math.nan, np.zeros(3)
    factor = 1.0 + suf.qsign * beta * suf.qsigma
    qn2, qm2 = suf.qn2, suf.qm2
    # (sums of products, not np.dot: BLAS threads cost more than they save here)
    nll = (total - total * math.log(total / expected) + (qn2 + R * qm2) / A
           - float(np.sum(suf.qweight * np.log(factor))))
    ratio = total / expected
    grad = np.array([
        ratio * float(np.sum(FG * q2)) / A - (qn2 + R * qm2) / A,
        -ratio * float(np.sum(FG * suf.m ** 2)) / A + qm2 / A,
        ratio * float(np.sum(F * (suf.e1[1] - suf.e1[0])))
        - float(np.sum(suf.qweight * suf.qsign * suf.qsigma / factor)),
    ])
    return nll, ratio, grad


def _fit_rates(data: EscapeData, w_interval: NDArray[np.float64],
               start: NDArray[np.float64], segregation: bool) -> NDArray[np.float64]:
    """``(log A, R, log k0, beta)`` of the best fit (``beta = 0`` without
    segregation): L-BFGS-B on the profile likelihood, with its gradient."""
    from scipy.optimize import minimize

    suf = _sufficient(data, w_interval)
    limit = (1.0 - 1e-3) / suf.sigma_max if suf.sigma_max > 0 else None
    if segregation:
        def fun(theta):
            value, _, grad = _profile_nll(theta, suf)
            return value, grad
        x0 = np.array([start[0], start[1], start[3]])
        bounds = [LOG_A_BOUNDS, R_BOUNDS, (None if limit is None else -limit, limit)]
    else:
        def fun(theta):
            value, _, grad = _profile_nll(np.append(theta, 0.0), suf)
            return value, grad[:2]
        x0 = np.array([start[0], start[1]])
        bounds = [LOG_A_BOUNDS, R_BOUNDS]
    result = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                      options={"ftol": 1e-13, "gtol": 1e-9, "maxiter": 2000})
    x = result.x if segregation else np.append(result.x, 0.0)
    k0 = _profile_nll(x, suf)[1]
    return np.array([x[0], x[1], math.log(k0), x[2]], dtype=np.float64)


def relax(nm: NDArray[np.float64], t: NDArray[np.float64], lam: float,
          s0: NDArray[np.float64]) -> NDArray[np.float64]:
    """The solution at the sample times ``t`` [k] of ``ds/dt = lam (n m - s)``,
    ``n m`` [k, K] held from one sample to the next, from ``s0`` [K]:
    ``s_k = d_k s_(k-1) + (1 - d_k) nm_(k-1)``, ``d_k = exp(-lam (t_k - t_(k-1)))``
    (a linear filter when the samples are evenly spaced)."""
    nm = np.asarray(nm, dtype=np.float64)
    s0 = np.asarray(s0, dtype=np.float64)
    steps = np.diff(t)
    if steps.size and np.allclose(steps, steps[0], rtol=1e-9, atol=0.0):
        from scipy.signal import lfilter

        d = math.exp(-lam * float(steps[0]))
        out = np.empty_like(nm)
        out[0] = s0
        if t.size > 1:
            # y_k = d y_(k-1) + (1 - d) x_k with x_k = nm_(k-1), y_0 = s0
            out[1:] = lfilter([1.0 - d], [1.0, -d], nm[:-1], axis=0, zi=(d * s0)[None, :])[0]
        return out
    out = np.empty_like(nm)
    s = s0.copy()
    out[0] = s
    for k in range(1, t.size):
        decay = math.exp(-lam * (t[k] - t[k - 1]))
        s = nm[k - 1] + (s - nm[k - 1]) * decay
        out[k] = s
    return out


def fit_relaxation(data: EscapeData, lam_range: tuple[float, float] = (1e-5, 10.0),
                   block: int | None = None) -> dict[str, Any]:
    """``lam`` (per simulation time unit) of ``ds/dt = lam (n m - s)``: how the
    segregation index follows ``n m``.

    For each ``lam``, ``s(t)`` is the measured ``n m`` filtered by the relaxation
    (from ``s = n m`` at the first sample) and ``sigma`` is regressed on it,
    ``sigma = a + c s`` (least squares over the samples of each run, or of one
    time ``block``, every compartment); ``lam`` minimises the residual.  The model
    says ``a = 0`` and ``c = 1 / beta``: both are returned (``offset``,
    ``slope``) with ``r2``, the share of the variance of ``sigma`` explained.
    """
    from scipy.optimize import minimize_scalar

    nan = {"lam": math.nan, "offset": math.nan, "slope": math.nan, "r2": math.nan,
           "at_bound": False}
    keys = data.sample_run if block is None else data.sample_block
    pieces = [np.flatnonzero(keys == r) for r in np.unique(keys)
              if block is None or r == block]
    pieces = [p for p in pieces if p.size >= 3]
    if not pieces:
        return nan
    target = np.concatenate([data.sample_sigma[p].ravel() for p in pieces])
    spread = float(np.var(target))
    if spread == 0.0:
        return nan

    def regress(lam: float) -> tuple[float, float, float]:
        model = np.concatenate([
            relax(data.sample_nm[p], data.sample_t[p], lam, data.sample_nm[p][0]).ravel()
            for p in pieces])
        design = np.column_stack([np.ones_like(model), model])
        coef, *_ = np.linalg.lstsq(design, target, rcond=None)
        residual = float(np.mean((design @ coef - target) ** 2))
        return residual, float(coef[0]), float(coef[1])

    def cost(log_lam: float) -> float:
        return regress(math.exp(log_lam))[0]

    lo, hi = (math.log(x) for x in lam_range)
    grid = np.linspace(lo, hi, 41)
    costs = [cost(g) for g in grid]
    k = int(np.argmin(costs))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best = minimize_scalar(cost, bounds=(a, b), method="bounded", options={"xatol": 1e-6})
    lam = math.exp(float(best.x))
    residual, offset, slope = regress(lam)
    return {"lam": lam, "offset": offset, "slope": slope, "r2": 1.0 - residual / spread,
            "at_bound": bool(k in (0, grid.size - 1))}


@dataclass
class ModelFit:
    """Model parameters fitted to measured escape rates (see the module doc).

    ``A``, ``R``: the escape rate's parameters; ``k0``: its time unit (per
    simulation time unit: model time = ``k0`` t); ``beta``: ``s = beta sigma``;
    ``lam_sim``: the segregation relaxation per simulation time unit, ``lam`` the
    model's (``lam_sim / k0``); ``relaxation``:
    [`fit_relaxation`][granular_clock.analysis.fluxes.fit_relaxation]'s regression
    ``sigma = offset + slope s`` (the model: 0 and ``1 / beta``) and its ``r2``. ``errors``:
    bootstrap standard errors of each (``nan`` without a bootstrap); ``escapes``, ``duration``: what
    the fit saw.
    """

    A: float
    R: float
    k0: float
    beta: float
    lam_sim: float
    lam: float
    errors: dict[str, float]
    escapes: int
    duration: float
    segregation: bool
    bootstrap: int
    notes: list[str] = field(default_factory=list)
    relaxation: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        def clean(v: float) -> float | None:
            return None if not math.isfinite(v) else float(v)

        return {"A": clean(self.A), "R": clean(self.R), "k0": clean(self.k0),
                "beta": clean(self.beta), "lam_sim": clean(self.lam_sim),
                "lam": clean(self.lam),
                "errors": {k: clean(v) for k, v in self.errors.items()},
                "escapes": self.escapes, "duration": self.duration,
                "segregation": self.segregation, "bootstrap": self.bootstrap,
                "notes": self.notes,
                "relaxation": {k: (clean(v) if isinstance(v, float) else v)
                               for k, v in self.relaxation.items()}}

    def params(self) -> Any:
        """The fitted [`ModelParams`][granular_clock.model.equations.ModelParams]."""
        from granular_clock.model.equations import ModelParams

        lam = self.lam if math.isfinite(self.lam) and self.lam > 0 else 0.1
        return ModelParams(A=self.A, R=max(self.R, 0.0), lam=lam)


def fit_model(data: EscapeData, *, segregation: bool = True, bootstrap: int = 100,
              seed: int = 0) -> ModelFit:
    """Fit ``A``, ``R``, ``k0`` (and ``beta``, ``lam`` with ``segregation``) to the
    escapes of ``data`` by maximum likelihood; bootstrap over its time blocks."""
    if data.escapes < 10:
        raise UserInputError(
            f"only {data.escapes} crossings in the part analysed: too few to fit escape "
            "rates (run longer, or at a higher energy input)")
    if data.counts.shape[1] != 2:
        raise UserInputError("the model's fit needs exactly two species (small, big)")
    # a start of order 1 (k0 is profiled out)
    start = np.array([math.log(1.5), 3.0, 0.0, 0.0])
    theta = _fit_rates(data, np.ones(data.dt.size), start, segregation)
    notes: list[str] = []
    estimates = [theta]
    rng = np.random.default_rng(seed)
    n_blocks = int(data.block.max()) + 1 if data.block.size else 1
    if bootstrap and n_blocks >= 2:
        for _ in range(int(bootstrap)):
            draw = np.bincount(rng.integers(0, n_blocks, n_blocks), minlength=n_blocks)
            w_i = draw[data.block].astype(np.float64)
            estimates.append(_fit_rates(data, w_i, theta, segregation))
    elif bootstrap:
        notes.append("one time block: no bootstrap error bars")
    A, R, k0, beta = math.exp(theta[0]), float(theta[1]), math.exp(theta[2]), float(theta[3])
    for value, (lo, hi), name in ((theta[0], LOG_A_BOUNDS, "A"), (R, R_BOUNDS, "R")):
        if min(abs(value - lo), abs(value - hi)) < 1e-6:
            notes.append(f"{name} lies on the end of its search range")
    relaxation = fit_relaxation(data) if segregation else {"lam": math.nan}
    lam_sim = float(relaxation["lam"])
    if relaxation.get("at_bound"):
        notes.append("the segregation relaxation rate lies at the end of the range searched")
    errors = {k: math.nan for k in ("A", "R", "k0", "beta", "lam_sim", "lam")}
    if len(estimates) > 2:
        boot = np.array(estimates[1:])
        errors["A"] = float(np.std(np.exp(boot[:, 0]), ddof=1))
        errors["R"] = float(np.std(boot[:, 1], ddof=1))
        errors["k0"] = float(np.std(np.exp(boot[:, 2]), ddof=1))
        errors["beta"] = float(np.std(boot[:, 3], ddof=1)) if segregation else math.nan
    if segregation and math.isfinite(lam_sim):
        # lam from each time block on its own (a relaxation needs a stretch of
        # consecutive samples, which a resampled series would cut): the spread of
        # the block values over sqrt(blocks)
        lams = np.array([fit_relaxation(data, block=b)["lam"]
                         for b in np.unique(data.sample_block)])
        lams = lams[np.isfinite(lams)]
        if lams.size >= 3:
            errors["lam_sim"] = float(np.std(lams, ddof=1) / math.sqrt(lams.size))
            errors["lam"] = errors["lam_sim"] / k0
    return ModelFit(A=A, R=R, k0=k0, beta=beta, lam_sim=lam_sim,
                    lam=lam_sim / k0 if math.isfinite(lam_sim) else math.nan, errors=errors,
                    escapes=data.escapes, duration=data.duration, segregation=segregation,
                    bootstrap=len(estimates) - 1, notes=notes,
                    relaxation=dict(relaxation) if segregation else {})
