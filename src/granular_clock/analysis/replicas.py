"""Error bars from independent replicas: ``sweep --seeds K``, and the onset of
the oscillation.

A sweep with ``K`` seeds runs ``K`` independent simulations (same parameters,
seeds ``seed, seed + 1, ...`` in point order) at every value.
[`summarize`][granular_clock.analysis.replicas.summarize] turns their rows into one row per value:
the mean of every numeric column over the replicas where it is defined, its standard error
``s / sqrt(n)`` (``s`` the sample standard deviation, ``ddof = 1``; ``None`` below two replicas),
the number ``n`` of replicas that gave it, and the majority regime with the share of replicas that
agree.

[`oscillation_onset`][granular_clock.analysis.replicas.oscillation_onset] estimates where the
oscillation is born, ``gamma*``, from the squared oscillation amplitude. Near a supercritical Hopf
point the amplitude of the cycle grows as the square root of the distance from it, so ``A_osc^2``
falls linearly to zero at the onset: a straight line is fitted to ``A_osc^2`` against the parameter
over the periodic points nearest the homogeneous side, and its root is the estimate. Its confidence
interval comes from a bootstrap over replicas (each point's replicas resampled with replacement, the
line refitted, the 2.5 and 97.5 percentiles of the roots).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: Columns that are labels, not measurements (never averaged).
LABELS = ("seed", "file", "status", "regime", "reason")


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, int | float) and math.isfinite(value):
        return float(value)
    return None


def summarize(rows: Sequence[Mapping[str, Any]], parameter: str) -> list[dict[str, Any]]:
    """One row per parameter value (in order of first appearance): ``<parameter>``,
    ``replicas``, ``regime`` (majority), ``regime_agreement`` (its share), and for
    every numeric column ``c``: ``c`` (mean), ``c_se`` (standard error) and
    ``c_n`` (replicas with a finite value).  The numeric columns are those of the
    value's first row; ``None``, strings, bools and non-finite numbers count as
    missing."""
    import pandas as pd

    if not rows:
        return []
    frame = pd.DataFrame([dict(row) for row in rows])
    columns = [c for c in frame.columns if c not in LABELS and c != parameter]
    numbers = frame[columns].map(_number).astype(np.float64)  # missing -> NaN
    groups = numbers.groupby(frame[parameter], sort=False)
    # pandas' sem is s / sqrt(n) with ddof = 1 over the non-missing values
    mean, se, count = groups.mean(), groups.sem(ddof=1), groups.count()
    out = []
    for value, members in frame.groupby(parameter, sort=False):
        # the majority regime, ties to the first seen (Counter keeps that order)
        regimes = Counter(str(rows[i].get("regime")) for i in members.index)
        regime, votes = regimes.most_common(1)[0]
        summary: dict[str, Any] = {parameter: rows[members.index[0]][parameter],
                                   "replicas": len(members), "regime": regime,
                                   "regime_agreement": votes / len(members)}
        first = rows[members.index[0]]
        for column in (c for c in first if c not in LABELS and c != parameter):
            n = int(count.at[value, column])
            summary[column] = float(mean.at[value, column]) if n else None
            summary[f"{column}_se"] = float(se.at[value, column]) if n >= 2 else None
            summary[f"{column}_n"] = n
        out.append(summary)
    return out


def oscillation_onset(rows: Sequence[Mapping[str, Any]], parameter: str, species: str, *,
                      points: int = 3, resamples: int = 2000,
                      seed: int = 0, subtract_floor: bool = True) -> dict[str, Any]:
    """``gamma*`` from the squared oscillation amplitude (see the module docstring).

    Parameters
    ----------
    rows : sequence of mapping
        Sweep rows (replicas included), with ``regime`` and
        ``oscillation_<species>``.
    parameter : str
        The swept column.
    species : str
    points : int
        Periodic values nearest the onset used in the fit (at least 2).
    resamples : int
        Bootstrap resamples for the confidence interval.
    subtract_floor : bool
        Subtract the noise floor first: the mean squared amplitude at the
        homogeneous value nearest the boundary (the amplitude measured on a
        finite system never falls to 0: on the default system it is about 0.12
        for the small discs where nothing oscillates, which put the extrapolated
        ``gamma*`` at 1.2, far into the homogeneous range, without it).

    Returns
    -------
    dict
        ``estimate``, ``ci95`` (``[low, high]``, ``None`` without replicas),
        ``values`` (the parameter values fitted), ``method``; or ``estimate``
        ``None`` and ``reason`` when the sweep cannot tell (fewer than two
        periodic values, no periodic-homogeneous boundary, a line that does not
        fall towards it).
    """
    column = f"oscillation_{species}"
    summary = summarize(rows, parameter)
    periodic = sorted(float(s[parameter]) for s in summary if s["regime"] == "periodic")
    homogeneous = sorted(float(s[parameter]) for s in summary if s["regime"] == "homogeneous")
    method = (f"linear fit of {column}^2 against {parameter} over the {points} periodic values "
              "nearest the homogeneous side; bootstrap over replicas")
    if len(periodic) < 2:
        return {"estimate": None, "ci95": None, "method": method,
                "reason": f"{len(periodic)} periodic value(s): a line needs two"}
    if not homogeneous:
        return {"estimate": None, "ci95": None, "method": method,
                "reason": "no homogeneous value: the onset is outside the sweep"}
    side = 1.0 if np.median(homogeneous) > np.median(periodic) else -1.0
    chosen = sorted(periodic, key=lambda v: -side * v)[:max(points, 2)]
    samples = {v: [x * x for x in (_number(r.get(column)) for r in rows
                                   if float(r[parameter]) == v) if x is not None]
               for v in chosen}
    samples = {v: s for v, s in samples.items() if s}
    if len(samples) < 2:
        return {"estimate": None, "ci95": None, "method": method,
                "reason": f"{column} is missing at the periodic values"}
    # the noise floor: what the amplitude measures where nothing oscillates (the
    # finite-N fluctuations), at the homogeneous value nearest the boundary
    nearest = min(homogeneous, key=lambda v: abs(v - chosen[0]))
    floor_samples = [x * x for x in (_number(r.get(column)) for r in rows
                                     if float(r[parameter]) == nearest) if x is not None]
    if not subtract_floor:
        floor_samples = []
    if floor_samples:
        method += (f", minus the noise floor (the mean {column}^2 at the homogeneous "
                   f"{parameter} = {nearest:g})")

    def root(means: Mapping[float, float], floor: float = 0.0) -> float | None:
        x = np.array(list(means))
        y = np.array([means[v] for v in means]) - floor
        slope, intercept = np.polyfit(x, y, 1)
        if slope * side >= 0:  # the square must fall towards the homogeneous side
            return None
        return float(-intercept / slope)

    floor = float(np.mean(floor_samples)) if floor_samples else 0.0
    estimate = root({v: float(np.mean(s)) for v, s in samples.items()}, floor)
    if estimate is None:
        return {"estimate": None, "ci95": None, "method": method, "values": sorted(samples),
                "reason": f"{column}^2 does not fall towards the homogeneous side"}
    ci = None
    if any(len(s) >= 2 for s in samples.values()):
        rng = np.random.default_rng(seed)
        roots = []
        for _ in range(resamples):
            means = {v: float(np.mean(rng.choice(s, size=len(s)))) for v, s in samples.items()}
            f = (float(np.mean(rng.choice(floor_samples, size=len(floor_samples))))
                 if floor_samples else 0.0)
            r = root(means, f)
            if r is not None:
                roots.append(r)
        if len(roots) >= 0.9 * resamples:
            ci = [float(np.percentile(roots, 2.5)), float(np.percentile(roots, 97.5))]
    return {"estimate": estimate, "ci95": ci, "values": sorted(samples), "method": method}


#: Regimes that count as frozen (below ``gamma**``) and as moving (above it).
FROZEN = ("asymmetric",)
MOVING = ("periodic", "intermittent")


def freezing_point(rows: Sequence[Mapping[str, Any]], parameter: str, *,
                   resamples: int = 2000, seed: int = 0) -> dict[str, Any]:
    """``gamma**``: where the replicas stop moving and freeze in an asymmetric state.

    At each value the fraction ``p`` of replicas classified ``asymmetric`` (of those
    ``asymmetric``, ``periodic`` or ``intermittent``); ``gamma**`` is where ``p``
    falls through 1/2 between the highest value with ``p >= 1/2`` and the next one
    up, by linear interpolation (a replica-counting estimate: it needs no model of
    the transition).  The 95 % interval resamples the replicas at each value with
    replacement (bootstrap), ``resamples`` times, and where every replica on
    either side agrees it spans the two bracketing values (the grid's resolution).

    Returns ``estimate``, ``ci95``, ``fractions`` (value -> ``p`` and replica count)
    and ``method``; or ``estimate`` ``None`` with ``reason`` when the sweep holds no
    frozen value or none above it.
    """
    method = ("fraction of replicas frozen (asymmetric) against the parameter, "
              "interpolated through 1/2; bootstrap over replicas")
    groups: dict[float, list[int]] = {}
    for row in rows:
        regime = row.get("regime")
        if regime in FROZEN or regime in MOVING:
            groups.setdefault(float(row[parameter]), []).append(int(regime in FROZEN))
    values = sorted(groups)
    fractions = {v: {"frozen": float(np.mean(groups[v])), "replicas": len(groups[v])}
                 for v in values}

    def crossing(p: Mapping[float, float]) -> float | None:
        frozen = [v for v in values if p[v] >= 0.5]
        if not frozen:
            return None
        low = max(frozen)
        above = [v for v in values if v > low]
        if not above:
            return None
        high = above[0]
        a, b = p[low], p[high]
        return float(low + (a - 0.5) / (a - b) * (high - low)) if a != b else float(high)

    estimate = crossing({v: fractions[v]["frozen"] for v in values})
    if estimate is None:
        reason = ("no value with half the replicas frozen" if not any(
            f["frozen"] >= 0.5 for f in fractions.values())
            else "no moving value above the frozen ones: the transition is outside the sweep")
        return {"estimate": None, "ci95": None, "fractions": fractions, "method": method,
                "reason": reason}
    rng = np.random.default_rng(seed)
    roots = []
    for _ in range(resamples):
        p = {v: float(np.mean(rng.choice(groups[v], size=len(groups[v])))) for v in values}
        r = crossing(p)
        if r is not None:
            roots.append(r)
    ci = None
    if len(roots) >= 0.9 * resamples and any(len(g) >= 2 for g in groups.values()):
        ci = [float(np.percentile(roots, 2.5)), float(np.percentile(roots, 97.5))]
        # the grid's resolution: where every replica agrees on either side, the
        # bootstrap cannot move the crossing, which lies anywhere between the two
        # values that bracket it
        frozen = [v for v in values if fractions[v]["frozen"] >= 0.5]
        low = max(frozen)
        high = min(v for v in values if v > low)
        ci = [min(ci[0], low), max(ci[1], high)] if (
            fractions[low]["frozen"] == 1.0 and fractions[high]["frozen"] == 0.0) else ci
    return {"estimate": estimate, "ci95": ci, "fractions": fractions, "method": method}
