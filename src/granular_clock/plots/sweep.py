"""Figures of parameter sweeps: the bifurcation diagram (paper, Fig. 2a left) and the
one-component demon beside the Eggers pitchfork (paper, section 2).

The Eggers one-component model ``dn/dt = -n F(n) + (1 - n) F(1 - n)`` with
``F(n) = exp(-n^2 / A)`` comes from [`granular_clock.model.eggers`][granular_clock.model.eggers]
([`eggers_branches`][granular_clock.plots.sweep.eggers_branches] tabulates its fixed points).
Linearising at ``n = 1/2``: ``f'(1/2) = -2 F(1/2) (1 - 1/(2A))``, so the symmetric state loses
stability at ``A_c = 1/2`` and two asymmetric states ``n_* = 1/2 +- a`` branch off (supercritical
pitchfork, ``a ~ sqrt(A_c - A)``).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from granular_clock.model.eggers import EGGERS_PITCHFORK_A, eggers_fixed_points

#: Background colour of each regime in the bifurcation diagram.
REGIME_COLORS = {
    "homogeneous": "#dbe9f6",
    "periodic": "#fde2c4",
    "intermittent": "#e6dcf0",
    "asymmetric": "#f6d5d5",
}

#: Critical ``A`` of the Eggers one-component model.
EGGERS_A_CRITICAL = EGGERS_PITCHFORK_A


def eggers_branches(A_values: ArrayLike) -> dict[str, np.ndarray]:
    """Fixed points of the Eggers model against ``A`` (from
    [`granular_clock.model.eggers.eggers_fixed_points`][granular_clock.model.eggers.eggers_fixed_points]).

    Parameters
    ----------
    A_values : array_like
        Positive values of ``A``.

    Returns
    -------
    dict
        ``A`` [k]; ``asymmetry`` [k], ``|n_* - 1/2|`` of the stable asymmetric
        fixed points (``0`` where there are none, ``A >= 1/2``);
        ``symmetric_stable`` [k] bool, whether ``n = 1/2`` is stable.
    """
    A_values = np.asarray(A_values, dtype=np.float64)
    asym = np.zeros_like(A_values)
    stable_sym = np.zeros(A_values.shape, dtype=bool)
    for i, A in enumerate(A_values):
        for n, _, stable in eggers_fixed_points(float(A)):
            if abs(n - 0.5) < 1e-9:
                stable_sym[i] = stable
            elif stable:
                asym[i] = max(asym[i], abs(n - 0.5))
    return {"A": A_values, "asymmetry": asym, "symmetric_stable": stable_sym}


def _table(result: Any):
    return result.table if hasattr(result, "table") else result


def _regime_spans(x: np.ndarray, regimes: Sequence[str]) -> list[tuple[float, float, str]]:
    """``(left, right, regime)`` around each distinct x (majority regime), edges at midpoints."""
    xs = np.unique(x)
    majority = []
    for value in xs:
        votes = Counter(r for r, xv in zip(regimes, x, strict=True) if xv == value and r)
        majority.append(votes.most_common(1)[0][0] if votes else "")
    if xs.size == 1:
        half = 0.05 * abs(xs[0]) or 0.5
        edges = np.array([xs[0] - half, xs[0] + half])
    else:
        mids = 0.5 * (xs[1:] + xs[:-1])
        edges = np.concatenate([[xs[0] - (mids[0] - xs[0])], mids, [xs[-1] + (xs[-1] - mids[-1])]])
    return [(edges[i], edges[i + 1], majority[i]) for i in range(xs.size)]


def plot_bifurcation(
    result: Any,
    ax=None,
    *,
    parameter: str | None = None,
    species: Sequence[str] | None = None,
    shade: bool = True,
):
    """Bifurcation diagram of a sweep: oscillation amplitude and ``A_asym`` per species.

    Parameters
    ----------
    result : SweepResult or pandas.DataFrame
        A sweep (its table has columns ``<parameter>``, ``regime``,
        ``asymmetry_<species>``, ``oscillation_<species>``).
    ax : matplotlib Axes, optional
    parameter : str, optional
        The swept column; default ``result.parameter``.
    species : sequence of str, optional
        Species to draw; default all.
    shade : bool
        Shade each point's interval by its regime (majority over replicas).

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    table = _table(result)
    parameter = parameter or getattr(result, "parameter", None) or table.columns[0]
    if species is None:
        species = getattr(result, "species_names", None) or [
            c.removeprefix("asymmetry_") for c in table.columns if c.startswith("asymmetry_")
        ]
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
    x = table[parameter].to_numpy(dtype=np.float64)
    order = np.argsort(x, kind="stable")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    used = []
    if shade and len(table):
        for left, right, regime in _regime_spans(x, list(table["regime"].fillna(""))):
            if regime:
                ax.axvspan(left, right, color=REGIME_COLORS.get(regime, "0.9"), lw=0, zorder=0)
                used.append(regime)
    for k, name in enumerate(species):
        color = colors[k % len(colors)]
        for column, marker, ls, label in (
            (f"oscillation_{name}", "o", "-", f"oscillation amplitude, {name}"),
            (f"asymmetry_{name}", "s", "--", rf"$A_{{asym}}$, {name}"),
        ):
            if column not in table:
                continue
            y = table[column].to_numpy(dtype=np.float64)
            ax.plot(x[order], y[order], marker=marker, ls="none", color=color, ms=5,
                    mfc="none" if marker == "s" else color, label=label, zorder=3)
            xs = np.unique(x)
            means = [np.nanmean(y[x == v]) if np.isfinite(y[x == v]).any() else np.nan
                     for v in xs]
            ax.plot(xs, means, ls=ls, color=color, lw=1.0, zorder=2)
            # standard errors of the means where a value has replicas
            error_list = []
            for v in xs:
                finite = y[(x == v) & np.isfinite(y)]
                error_list.append(np.std(finite, ddof=1) / np.sqrt(finite.size)
                                  if finite.size >= 2 else np.nan)
            errors = np.asarray(error_list)
            if np.isfinite(errors).any():
                ax.errorbar(xs, means, yerr=np.where(np.isfinite(errors), errors, 0.0),
                            fmt="none", ecolor=color, elinewidth=1.0, capsize=3, zorder=2)
    ax.set_xlabel(parameter if parameter != "gamma" else r"energy input $\gamma$")
    ax.set_ylabel("amplitude")
    ax.set_ylim(bottom=0)
    handles, labels = ax.get_legend_handles_labels()
    for regime in dict.fromkeys(used):
        handles.append(Patch(color=REGIME_COLORS.get(regime, "0.9"), label=regime))
        labels.append(regime)
    ax.legend(handles, labels, frameon=False, fontsize="small", loc="best")
    return ax


def critical_value(
    x: ArrayLike, asymmetry: ArrayLike, threshold: float
) -> float:
    """Where the asymmetry first exceeds ``threshold`` coming down in ``x``.

    The midpoint between the smallest ``x`` above which every point is below
    ``threshold`` and the next point below it; NaN if no point (or every point)
    is above the threshold.
    """
    x = np.asarray(x, dtype=np.float64)
    a = np.asarray(asymmetry, dtype=np.float64)
    xs = np.unique(x)
    means = np.array([np.nanmean(a[x == v]) for v in xs])
    broken = means > threshold
    if not broken.any() or broken.all():
        return math.nan
    last = np.nonzero(broken)[0].max()
    if last == xs.size - 1:
        return math.nan
    return 0.5 * (xs[last] + xs[last + 1])


def plot_one_component(
    result: Any,
    *,
    species: str | None = None,
    A_values: ArrayLike | None = None,
    threshold: float | None = None,
    axes=None,
):
    """The one-component demon's ``A_asym(gamma)`` beside the Eggers pitchfork.

    Parameters
    ----------
    result : SweepResult or pandas.DataFrame
        A ``gamma`` sweep of one species
        ([`one_component_sweep`][granular_clock.analysis.sweep.one_component_sweep]).
    species : str, optional
        The species column; default the only one.
    A_values : array_like, optional
        ``A`` grid of the Eggers panel; default 0.15 .. 0.8.
    threshold : float, optional
        Estimate ``gamma_c`` where ``A_asym`` crosses this level
        ([`critical_value`][granular_clock.plots.sweep.critical_value]); default: from the regime
        column, midway between the largest ``gamma`` classified ``asymmetric`` and the next point.
        The dotted line is the binomial noise level ``sqrt(2/pi) sqrt(1/(4N))`` of ``A_asym`` for
        ``N`` independent discs at ``n = 1/2``.
    axes : pair of Axes, optional

    Returns
    -------
    (Axes, Axes), float
        The two panels and the estimated ``gamma_c`` (NaN if not bracketed).
    """
    import matplotlib.pyplot as plt

    table = _table(result)
    if species is None:
        cols = [c for c in table.columns if c.startswith("asymmetry_")]
        if len(cols) != 1:
            raise ValueError(f"give species=..., the table has {cols}")
        species = cols[0].removeprefix("asymmetry_")
    base = getattr(result, "base", None)
    count = base.species[0].count if base is not None else None
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax_md, ax_model = axes
    gamma = table["gamma"].to_numpy(dtype=np.float64)
    asym = table[f"asymmetry_{species}"].to_numpy(dtype=np.float64)
    order = np.argsort(gamma, kind="stable")
    ax_md.plot(gamma[order], asym[order], "o-", color="C3", ms=5, lw=1,
               label=r"event-driven, $\langle|n-1/2|\rangle$")
    if count is not None:
        noise = math.sqrt(2 / math.pi) * math.sqrt(0.25 / count)
        ax_md.axhline(noise, color="0.5", lw=0.8, ls=":", label=f"binomial noise, N = {count}")
    if threshold is not None:
        gamma_c = critical_value(gamma, asym, threshold)
    elif "regime" in table:
        broken = (table["regime"] == "asymmetric").to_numpy(dtype=np.float64)
        gamma_c = critical_value(gamma, broken, 0.5)
    else:
        gamma_c = math.nan
    if math.isfinite(gamma_c):
        ax_md.axvline(gamma_c, color="C3", lw=0.8, ls="--",
                      label=rf"$\gamma_c \approx {gamma_c:.3g}$")
    ax_md.set_xlabel(r"energy input $\gamma$")
    ax_md.set_ylabel(r"asymmetry $A_{asym} = \langle |n - 1/2| \rangle$")
    ax_md.set_ylim(-0.01, 0.52)
    ax_md.set_title("one-component demon (simulation)")
    ax_md.legend(frameon=False, fontsize="small")

    A = np.linspace(0.15, 0.8, 300) if A_values is None else np.asarray(A_values, float)
    A = np.unique(np.append(A, EGGERS_A_CRITICAL))  # the branch closes exactly at A_c
    branches = eggers_branches(A)
    below = A <= EGGERS_A_CRITICAL
    ax_model.plot(A[below], branches["asymmetry"][below], "-", color="C0",
                  label="asymmetric states (stable)")
    ax_model.plot(A[~below], np.zeros((~below).sum()), "-", color="C0", lw=2,
                  label=r"$n = 1/2$ (stable)")
    ax_model.plot(A[below], np.zeros(below.sum()), "--", color="C0",
                  label=r"$n = 1/2$ (unstable)")
    ax_model.axvline(EGGERS_A_CRITICAL, color="0.5", lw=0.8, ls=":")
    ax_model.set_xlabel(r"Eggers parameter $A$ ($F(n) = e^{-n^2/A}$)")
    ax_model.set_ylabel(r"$|n_* - 1/2|$")
    ax_model.set_ylim(-0.01, 0.52)
    ax_model.set_title(r"Eggers model: pitchfork at $A_c = 1/2$")
    ax_model.legend(frameon=False, fontsize="small")
    return (ax_md, ax_model), gamma_c


#: Marker colour of each regime in the regime map (stronger than the backgrounds).
REGIME_MARKERS = {
    "homogeneous": "#4a90d9",
    "periodic": "#e8871e",
    "intermittent": "#8e6bbf",
    "asymmetric": "#c94a4a",
}


def plot_regime_map(boxes: Sequence[tuple[str, Sequence[Mapping[str, Any]]]], *,
                    parameter: str = "gamma", ax=None, title: str | None = None):
    """Regimes of several sweeps in one figure: one row per box (label, sweep
    rows), one column per value of ``parameter``, one marker per replica coloured
    by its regime (the sweep's classifier), and on the right of each row the
    number of seeds and the median collisions a run.  Returns the axes."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    if ax is None:
        _, ax = plt.subplots(figsize=(9, 0.8 + 0.75 * len(boxes)), constrained_layout=True)
    used: list[str] = []
    for y, (_, rows) in enumerate(boxes):
        by_value: dict[float, list[Mapping[str, Any]]] = {}
        for row in rows:
            by_value.setdefault(float(row[parameter]), []).append(row)
        collisions = [float(r["collisions"]) for r in rows if r.get("collisions")]
        for x, group in sorted(by_value.items()):
            k = len(group)
            for j, row in enumerate(sorted(group, key=lambda r: r.get("seed", 0))):
                regime = row.get("regime") or "unknown"
                used.append(regime)
                offset = (j - (k - 1) / 2) * 0.18
                ax.plot(x, y + offset, "o", ms=9, color=REGIME_MARKERS.get(regime, "0.6"),
                        mec="k", mew=0.4)
        seeds = max((len(g) for g in by_value.values()), default=0)
        note = f"{seeds} seeds"
        if collisions:
            note += f", {np.median(collisions) / 1e6:.0f}M coll."
        ax.annotate(note, (1.01, y), xycoords=("axes fraction", "data"), va="center",
                    fontsize=8)
    ax.set_yticks(range(len(boxes)), [label for label, _ in boxes])
    ax.set_ylim(-0.6, len(boxes) - 0.4)
    ax.set_xlabel(parameter)
    handles = [Line2D([], [], ls="", marker="o", ms=8, mec="k", mew=0.4,
                      color=REGIME_MARKERS.get(r, "0.6"), label=r) for r in dict.fromkeys(used)]
    ax.legend(handles=handles, loc="upper center",
              bbox_to_anchor=(0.5, -0.18 - 0.02 * len(boxes)), ncol=len(handles),
              frameon=False)
    if title:
        ax.set_title(title)
    return ax
