"""Candidate escape-rate laws, fitted to a run's crossings and compared by the
held-out likelihood of its escapes (``docs/rates.md``, "Richer rate laws").

Every law gives the escape rate per disc of a species out of a compartment in
the state ``(n, m, sigma)`` (fractions of all small and all big discs, vertical
segregation index), in simulation time units:

``shared``
    the paper's law, one ``F`` for both species:
    ``k0 exp(-(n^2 + R m^2) / A) (1 -/+ beta sigma)`` (small: ``-``), fitted by
    `granular_clock.analysis.fluxes`;
``species``
    the same form with its own ``k0``, ``A``, ``R`` and ``beta`` for each
    species, ``F_small(n, m, sigma)`` and ``F_big(n, m, sigma)``;
``surface``
    the reference: for each species a rate constant on each cell of a
    ``bins x bins`` grid of ``(n, m)``, times ``(1 -/+ beta sigma)`` (``beta``
    of each species profiled).  Each cell's rate is ``(W + a) / (E + a / r)``,
    ``W`` its escapes, ``E`` its (segregation-weighted) exposure, ``r`` the
    species' pooled rate and ``a = SURFACE_PRIOR`` one pseudo-escape: a cell with
    no escape keeps a positive rate, a cell never visited the pooled rate.

*Held-out likelihood*: the run's time blocks (``EscapeData.block``) are left
out one at a time; each law is fitted on the other blocks and its
log-likelihood ``sum_escapes log rate - integral N rate dt`` evaluated on the
block left out, which the fit never saw.  The sum over blocks is the law's
held-out log-likelihood; its standard error against another law comes from the
spread of the per-block differences (``sqrt(B) std``).

*Selection* (`select_law`): the laws are ordered by complexity
(``shared`` < ``species`` < ``surface``); the simplest law whose held-out
log-likelihood falls short of the best one's by no more than
``SELECTION_SE`` standard errors of their difference is chosen.  That is a
choice (a one-law-simpler tie-break in favour of fewer parameters), written
here and in ``docs/rates.md``; it is fixed before looking at any run's clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from granular_clock.analysis.fluxes import (
    FACTOR_FLOOR,
    LOG_A_BOUNDS,
    R_BOUNDS,
    EscapeData,
    _profile_nll,
    _Sufficient,
    _sufficient,
)

#: Order of complexity of the candidate laws.
LAW_NAMES = ("shared", "species", "surface")
#: Pseudo-escapes of each cell of the surface (at the species' pooled rate).
SURFACE_PRIOR = 1.0
#: Bins of ``n`` and of ``m`` of the surface.
SURFACE_BINS = 8
#: A simpler law is kept while it is within this many standard errors of the best.
SELECTION_SE = 2.0
SIGN = (-1.0, 1.0)


def _factor(species: int, beta: float, sigma: Any) -> Any:
    return np.maximum(1.0 + SIGN[species] * beta * sigma, FACTOR_FLOOR)


@dataclass(frozen=True)
class SharedLaw:
    """The paper's law: one ``F`` for both species."""

    A: float
    R: float
    k0: float
    beta: float
    name: str = "shared"

    @property
    def n_params(self) -> int:
        return 4

    def rate(self, species: int, n: float, m: float, sigma: float) -> float:
        f = max(1.0 + SIGN[species] * self.beta * sigma, FACTOR_FLOOR)
        return self.k0 * math.exp(-(n * n + self.R * m * m) / self.A) * f

    def rates(self, species: int, n: NDArray[np.float64], m: NDArray[np.float64],
              sigma: NDArray[np.float64]) -> NDArray[np.float64]:
        return (self.k0 * np.exp(-(n * n + self.R * m * m) / self.A)
                * _factor(species, self.beta, sigma))

    def to_dict(self) -> dict[str, Any]:
        return {"law": self.name, "A": self.A, "R": self.R, "k0": self.k0, "beta": self.beta}


@dataclass(frozen=True)
class SpeciesLaw:
    """``F_small`` and ``F_big``: ``(k0, A, R, beta)`` of each species."""

    small: tuple[float, float, float, float]
    big: tuple[float, float, float, float]
    name: str = "species"

    @property
    def n_params(self) -> int:
        return 8

    def rate(self, species: int, n: float, m: float, sigma: float) -> float:
        k0, A, R, beta = self.small if species == 0 else self.big
        f = max(1.0 + SIGN[species] * beta * sigma, FACTOR_FLOOR)
        return k0 * math.exp(-(n * n + R * m * m) / A) * f

    def rates(self, species: int, n: NDArray[np.float64], m: NDArray[np.float64],
              sigma: NDArray[np.float64]) -> NDArray[np.float64]:
        k0, A, R, beta = self.small if species == 0 else self.big
        return k0 * np.exp(-(n * n + R * m * m) / A) * _factor(species, beta, sigma)

    def to_dict(self) -> dict[str, Any]:
        keys = ("k0", "A", "R", "beta")
        return {"law": self.name, "small": dict(zip(keys, self.small, strict=True)),
                "big": dict(zip(keys, self.big, strict=True))}


@dataclass(frozen=True)
class SurfaceLaw:
    """Piecewise-constant rates on a grid of ``(n, m)`` for each species, times
    ``(1 -/+ beta sigma)``; ``values`` [2, bins, bins], ``beta`` (small, big)."""

    values: NDArray[np.float64]
    beta: tuple[float, float]
    name: str = "surface"

    @property
    def bins(self) -> int:
        return int(self.values.shape[1])

    @property
    def n_params(self) -> int:
        return int(self.values.size) + 2

    def _cell(self, x: Any) -> Any:
        return np.minimum((np.asarray(x) * self.bins).astype(np.int64), self.bins - 1)

    def rate(self, species: int, n: float, m: float, sigma: float) -> float:
        b = self.bins
        i, j = min(int(n * b), b - 1), min(int(m * b), b - 1)
        f = max(1.0 + SIGN[species] * self.beta[species] * sigma, FACTOR_FLOOR)
        return float(self.values[species, i, j]) * f

    def rates(self, species: int, n: NDArray[np.float64], m: NDArray[np.float64],
              sigma: NDArray[np.float64]) -> NDArray[np.float64]:
        return (self.values[species][self._cell(n), self._cell(m)]
                * _factor(species, self.beta[species], sigma))

    def to_dict(self) -> dict[str, Any]:
        return {"law": self.name, "bins": self.bins, "beta": list(self.beta),
                "values": self.values.tolist()}


Law = SharedLaw | SpeciesLaw | SurfaceLaw


# -- the state of every interval, once ---------------------------------------------------
@dataclass
class _States:
    n: NDArray[np.float64]        # [I, K]
    m: NDArray[np.float64]
    sigma: NDArray[np.float64]
    number: NDArray[np.float64]   # [I, 2, K]
    dt: NDArray[np.float64]       # [I]
    q: NDArray[np.int64]          # escapes: interval, compartment, species
    c: NDArray[np.int64]
    sp: NDArray[np.int64]


def _states(data: EscapeData) -> _States:
    counts = data.counts.astype(np.float64)
    two = data.escape_species < 2
    return _States(n=counts[:, 0, :] / data.totals[0], m=counts[:, 1, :] / data.totals[1],
                   sigma=data.sigma, number=counts[:, :2, :], dt=data.dt,
                   q=data.escape_interval[two], c=data.escape_compartment[two],
                   sp=data.escape_species[two])


def log_likelihood(law: Any, data: EscapeData, w_interval: NDArray[np.float64],
                   states: _States | None = None) -> float:
    """``sum_escapes w log rate - sum w dt N rate`` over the intervals weighted by
    ``w_interval`` (0/1 picks a part of the record)."""
    st = _states(data) if states is None else states
    total = 0.0
    for species in (0, 1):
        r = law.rates(species, st.n, st.m, st.sigma)
        total -= float(np.sum(w_interval[:, None] * st.dt[:, None] * st.number[:, species]
                              * r))
        pick = st.sp == species
        q, c = st.q[pick], st.c[pick]
        with np.errstate(divide="ignore"):
            total += float(np.sum(w_interval[q] * np.log(r[q, c])))
    return total


# -- fits -------------------------------------------------------------------------------
def _minimise(suf: _Sufficient, start: NDArray[np.float64]) -> tuple[float, float, float,
                                                                      float]:
    """``(k0, A, R, beta)`` maximising the profile likelihood of ``suf``."""
    from scipy.optimize import minimize

    limit = (1.0 - 1e-3) / suf.sigma_max if suf.sigma_max > 0 else None

    def fun(theta: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        value, _, grad = _profile_nll(theta, suf)
        return value, grad

    bounds = [LOG_A_BOUNDS, R_BOUNDS, (None if limit is None else -limit, limit)]
    result = minimize(fun, start, jac=True, method="L-BFGS-B", bounds=bounds,
                      options={"ftol": 1e-13, "gtol": 1e-9, "maxiter": 2000})
    k0 = _profile_nll(result.x, suf)[1]
    return float(k0), math.exp(float(result.x[0])), float(result.x[1]), float(result.x[2])


def fit_shared(data: EscapeData, w_interval: NDArray[np.float64] | None = None) -> SharedLaw:
    """The paper's law by maximum likelihood (weights ``w_interval``)."""
    w = np.ones(data.dt.size) if w_interval is None else w_interval
    k0, A, R, beta = _minimise(_sufficient(data, w), np.array([math.log(1.5), 3.0, 0.0]))
    return SharedLaw(A=A, R=R, k0=k0, beta=beta)


def _one_species(suf: _Sufficient, species: int) -> _Sufficient:
    other = 1 - species
    e0, e1 = suf.e0.copy(), suf.e1.copy()
    e0[other] = 0.0
    e1[other] = 0.0
    pick = suf.qsign == SIGN[species]
    qn, qm, qw = suf.qn[pick], suf.qm[pick], suf.qweight[pick]
    return _Sufficient(n=suf.n, m=suf.m, e0=e0, e1=e1, qn=qn, qm=qm,
                       qsigma=suf.qsigma[pick], qsign=suf.qsign[pick], qweight=qw,
                       qn2=float(np.sum(qw * qn * qn)), qm2=float(np.sum(qw * qm * qm)),
                       sigma_max=suf.sigma_max)


def fit_species(data: EscapeData,
                w_interval: NDArray[np.float64] | None = None) -> SpeciesLaw:
    """``F_small`` and ``F_big`` fitted each to its own species' escapes."""
    w = np.ones(data.dt.size) if w_interval is None else w_interval
    suf = _sufficient(data, w)
    start = np.array([math.log(1.5), 3.0, 0.0])
    small = _minimise(_one_species(suf, 0), start)
    big = _minimise(_one_species(suf, 1), start)
    return SpeciesLaw(small=small, big=big)


def fit_surface(data: EscapeData, w_interval: NDArray[np.float64] | None = None,
                bins: int = SURFACE_BINS) -> SurfaceLaw:
    """The binned reference surface (module doc), ``beta`` of each species profiled."""
    from scipy.optimize import minimize_scalar

    w = np.ones(data.dt.size) if w_interval is None else w_interval
    st = _states(data)
    cell_n = np.minimum((st.n * bins).astype(np.int64), bins - 1)
    cell_m = np.minimum((st.m * bins).astype(np.int64), bins - 1)
    cell = cell_n * bins + cell_m  # [I, K]
    sigma_max = float(np.max(np.abs(st.sigma))) if st.sigma.size else 0.0
    limit = (1.0 - 1e-3) / sigma_max if sigma_max > 0 else 0.0
    values = np.empty((2, bins, bins))
    betas = [0.0, 0.0]
    for species in (0, 1):
        expo = (w * st.dt)[:, None] * st.number[:, species]  # [I, K]
        pick = st.sp == species
        q, c = st.q[pick], st.c[pick]
        wq = w[q]
        qcell = cell[q, c]
        escapes = np.bincount(qcell, weights=wq, minlength=bins * bins)
        sig_q = st.sigma[q, c]

        def surface(beta: float, expo=expo, escapes=escapes, species=species):
            e = np.bincount(cell.ravel(), weights=(expo * _factor(species, beta, st.sigma)
                                                   ).ravel(), minlength=bins * bins)
            pooled = escapes.sum() / e.sum() if e.sum() > 0 else 1.0
            pooled = pooled if pooled > 0 else 1.0 / max(e.sum(), 1.0)
            return (escapes + SURFACE_PRIOR) / (e + SURFACE_PRIOR / pooled), e

        def nll(beta: float, species=species, wq=wq, qcell=qcell, sig_q=sig_q,
                surface=surface) -> float:
            c_cell, e = surface(beta)
            return float(np.sum(c_cell * e)
                         - np.sum(wq * np.log(c_cell[qcell]
                                              * _factor(species, beta, sig_q))))

        if limit > 0:
            best = minimize_scalar(nll, bounds=(-limit, limit), method="bounded",
                                   options={"xatol": 1e-6})
            betas[species] = float(best.x)
        values[species] = surface(betas[species])[0].reshape(bins, bins)
    return SurfaceLaw(values=values, beta=(betas[0], betas[1]))


FITTERS = {"shared": fit_shared, "species": fit_species, "surface": fit_surface}


def fit_laws(data: EscapeData) -> dict[str, Any]:
    """Every candidate law fitted on the whole of ``data``."""
    return {name: FITTERS[name](data) for name in LAW_NAMES}


def held_out(data: EscapeData, names: tuple[str, ...] = LAW_NAMES) -> dict[str, Any]:
    """Held-out log-likelihood of each law (module doc).

    Returns a dict: ``blocks`` (how many), ``escapes``, ``per_block`` {law:
    [B]}, ``total`` {law: float}, ``per_escape`` {law: float}.
    """
    st = _states(data)
    blocks = np.unique(data.block)
    if blocks.size < 2:
        from granular_clock.errors import UserInputError

        raise UserInputError("held-out likelihoods need at least 2 time blocks (--blocks)")
    per_block: dict[str, list[float]] = {name: [] for name in names}
    for b in blocks:
        train = (data.block != b).astype(np.float64)
        test = 1.0 - train
        for name in names:
            law = FITTERS[name](data, train)
            per_block[name].append(log_likelihood(law, data, test, st))
    escapes = int(st.q.size)
    total = {name: float(np.sum(v)) for name, v in per_block.items()}
    return {"blocks": int(blocks.size), "escapes": escapes, "per_block": per_block,
            "total": total,
            "per_escape": {name: v / max(escapes, 1) for name, v in total.items()}}


def select_law(heldout: dict[str, Any]) -> dict[str, Any]:
    """The simplest law within `SELECTION_SE` standard errors of the best
    held-out log-likelihood (module doc).  Returns ``chosen``, ``best`` and, for
    each law, its deficit against the best and the standard error of that."""
    names = [n for n in LAW_NAMES if n in heldout["total"]]
    best = max(names, key=lambda n: heldout["total"][n])
    b = np.asarray(heldout["per_block"][best])
    deficit, error = {}, {}
    for name in names:
        d = b - np.asarray(heldout["per_block"][name])
        deficit[name] = float(d.sum())
        error[name] = float(math.sqrt(d.size) * np.std(d, ddof=1)) if d.size > 1 else 0.0
    chosen = next(n for n in names if deficit[n] <= SELECTION_SE * error[n])
    return {"chosen": chosen, "best": best, "deficit": deficit, "deficit_error": error,
            "rule_se": SELECTION_SE}


def restrict(data: EscapeData, keep: NDArray[np.bool_]) -> EscapeData:
    """The intervals ``keep`` of ``data`` alone (escapes out of the others dropped),
    as if the rest had never been recorded."""
    import dataclasses

    keep = np.asarray(keep, dtype=bool)
    index = np.full(keep.size, -1, dtype=np.int64)
    index[keep] = np.arange(int(keep.sum()))
    escape = keep[data.escape_interval]
    return dataclasses.replace(
        data, dt=data.dt[keep], counts=data.counts[keep], sigma=data.sigma[keep],
        nm=data.nm[keep], block=data.block[keep], run=data.run[keep],
        escape_interval=index[data.escape_interval[escape]],
        escape_species=data.escape_species[escape],
        escape_compartment=data.escape_compartment[escape],
        duration=float(data.dt[keep].sum()))
