"""The paper's figures 2 and 3, from runs, a sweep table and the model.

- [`plot_fig2a_bifurcation`][granular_clock.plots.paper.plot_fig2a_bifurcation] -- Fig. 2a left:
  oscillation amplitude and ``A_asym`` against ``gamma`` (an event-driven sweep);
- [`plot_fig2a_spectrum`][granular_clock.plots.paper.plot_fig2a_spectrum] -- Fig. 2a right: Fourier
  transform of the autocorrelation of ``n_i^L(t)`` of a long run at ``gamma = 0.48``, log scale,
  main peak and satellites marked;
- [`plot_fig2b`][granular_clock.plots.paper.plot_fig2b] -- Fig. 2b: ``n_i^L(t)`` of the simulation
  at ``gamma = 0.58`` beside the model's ``n, m`` at ``lam = 0.1, R = 3, A = 1.67``;
- [`plot_fig3`][granular_clock.plots.paper.plot_fig3] -- Fig. 3: the model's bifurcation diagram in
  ``A`` and its phase diagram in ``(R, A)`` (drawn by
  [`granular_clock.plots.model`][granular_clock.plots.model]).

Notation as in the paper: ``n_1^L`` and ``n_2^L`` are the fractions of small and
big discs in box L (``n`` and ``m`` in the model), ``gamma = T_G / (m g H)``.
Simulation times are in ``sqrt(sigma1/g)``; model times in the model's units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from granular_clock.plots.snapshots import species_color

#: The model's parameters of Fig. 2b (paper, caption).
FIG2B_MODEL = {"lam": 0.1, "R": 3.0, "A": 1.67}
#: Model time shown in Fig. 2b (about six periods of about 90).
FIG2B_MODEL_T_END = 600.0

_TIME_LABEL = r"time $t$ [$\sqrt{\sigma_1/g}$]"


def _species_symbol(index: int) -> str:
    return rf"n_{index + 1}^L"


# ---------------------------------------------------------------------- Fig. 2a left
def plot_fig2a_bifurcation(table: Any, ax: Any = None, *, parameter: str = "gamma") -> Any:
    """Paper Fig. 2a (left): oscillation amplitude and ``A_asym`` against ``gamma``.

    Drawn by
    [`granular_clock.plots.sweep.plot_bifurcation`][granular_clock.plots.sweep.plot_bifurcation]
    (every replica as a marker, their mean as a line, each point's interval shaded by its regime),
    with the paper's axis label and title.

    Parameters
    ----------
    table : SweepResult or pandas.DataFrame
        The sweep
        ([`granular_clock.analysis.sweep.run_sweep`][granular_clock.analysis.sweep.run_sweep]), with
        columns ``gamma``, ``regime``, ``oscillation_<species>``, ``asymmetry_<species>``.
        Oscillation amplitude: half the mean peak-to-peak swing per cycle (``docs/analysis.md``);
        ``A_asym = <|n_i^L - 1/2|>``.
    ax : matplotlib Axes, optional
    parameter : str
        The swept column (``"gamma"``).

    Returns
    -------
    matplotlib Axes
    """
    from granular_clock.plots.sweep import plot_bifurcation

    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    plot_bifurcation(table, ax=ax, parameter=parameter)
    if parameter == "gamma":
        ax.set_xlabel(r"energy input $\gamma = T_G/(m g H)$")
    ax.set_ylabel(r"amplitude of $n_i^L(t)$")
    ax.set_title("bifurcation diagram (event-driven simulations)", fontsize=10)
    return ax


# --------------------------------------------------------------------- Fig. 2a right
def plot_fig2a_spectrum(
    t: ArrayLike,
    n_left: ArrayLike,
    ax: Any = None,
    *,
    species: Sequence[int] = (0, 1),
    species_names: Sequence[str] | None = None,
    t_min: float | None = None,
    spectrum_kwargs: Mapping[str, Any] | None = None,
    gamma: float | None = None,
    collisions: int | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Paper Fig. 2a (right): power spectrum (DFT of the autocorrelation) of ``n_i^L(t)``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times.
    n_left : array_like, shape (n, S)
        Fractions in box L.
    ax : matplotlib Axes, optional
    species : sequence of int
        Columns to draw (default both).
    species_names : sequence of str, optional
        Names of the columns, for the legend.
    t_min : float, optional
        Start of the stationary part; default automatic
        ([`stationary_part`][granular_clock.analysis.stationary.stationary_part]).
    spectrum_kwargs : mapping, optional
        Passed to [`Spectrum`][granular_clock.analysis.spectrum.Spectrum].
    gamma, collisions : optional
        For the title.

    Returns
    -------
    (Axes, dict)
        The axes and a summary per species name: ``peak_frequency``,
        ``peak_period``, ``quality_factor``, ``satellites`` (list of
        ``[frequency, relative_power]``), plus ``t_min``.
    """
    from granular_clock.analysis import Spectrum, stationary_part

    t = np.asarray(t, dtype=float)
    x = np.asarray(n_left, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    ts, xs, t_start = stationary_part(t, x, t_min=t_min)
    names = list(species_names) if species_names is not None else [
        f"species {s}" for s in range(x.shape[1])]
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5.5, 4.0), constrained_layout=True)
    summary: dict[str, Any] = {"t_min": float(t_start)}
    f_max = 0.0
    visible: list[tuple[Any, Any]] = []
    for s in species:
        spectrum = Spectrum(**dict(spectrum_kwargs or {})).compute(ts, xs[:, s])
        f, p = spectrum.frequency, spectrum.power
        positive = (p > 0) & (f > 0)
        color = species_color(s)
        f0 = spectrum.peak_frequency
        label = rf"${_species_symbol(s)}$ ({names[s]})"
        if math.isfinite(f0):
            label += rf", peak $T = {1 / f0:.0f}$"
        lower, upper = spectrum.confidence_band(0.95)
        ax.fill_between(f[positive], lower[positive], upper[positive], color=color,
                        alpha=0.15, lw=0)
        ax.semilogy(f[positive], p[positive], color=color, lw=1.1, label=label)
        if math.isfinite(f0):
            ax.plot([f0], [spectrum.peak_power], "v", color=color, ms=7, mec="k", mew=0.5)
            for peak in spectrum.satellites:
                ax.plot([peak.frequency], [peak.power], "o", color=color, ms=5, mfc="white")
            f_max = max(f_max, 4 * f0)
        visible.append((f, p))
        summary[names[s]] = {
            "peak_frequency": _finite(f0),
            "peak_period": _finite(spectrum.peak_period),
            "quality_factor": _finite(spectrum.quality_factor),
            "satellites": [[p.frequency, p.relative_power] for p in spectrum.satellites],
            "dof": spectrum.dof,
        }
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles, _ = ax.get_legend_handles_labels()
    handles += [
        Line2D([], [], ls="", marker="v", color="0.4", mec="k", mew=0.5, label="main peak"),
        Line2D([], [], ls="", marker="o", color="0.4", mfc="white",
               label="satellite peaks (1 % test)"),
        Patch(color="0.4", alpha=0.15, label="95 % confidence band"),
    ]
    ax.legend(handles=handles, fontsize=7, frameon=False, loc="upper right")
    if f_max > 0:
        ax.set_xlim(0, f_max)
        shown = np.concatenate([p[(f <= f_max) & (p > 0)] for f, p in visible])
        if shown.size:
            ax.set_ylim(shown.min() / 2, shown.max() * 3)
    ax.set_xlabel(r"frequency $f$ [$\sqrt{g/\sigma_1}$]")
    ax.set_ylabel(r"power spectrum $S(f)$ of $n_i^L(t)$")
    title = "spectrum"
    if gamma is not None:
        title += rf", $\gamma = {gamma:g}$"
    if collisions is not None:
        title += rf", ${_sci(collisions)}$ collisions"
    ax.set_title(title, fontsize=10)
    return ax, summary


def _finite(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _sci(value: float) -> str:
    exponent = int(math.floor(math.log10(value))) if value > 0 else 0
    mantissa = value / 10**exponent
    return rf"{mantissa:.1f} \times 10^{{{exponent}}}"


# --------------------------------------------------------------------------- Fig. 2b
def model_fig2b(t_end: float = FIG2B_MODEL_T_END, dt_sample: float = 0.5) -> Any:
    """The model's trajectory of Fig. 2b (``lam = 0.1, R = 3, A = 1.67``, Fig. 1a start).

    Returns
    -------
    granular_clock.model.integrate.ModelRun
    """
    from granular_clock.model.equations import ModelParams
    from granular_clock.model.integrate import simulate_model

    params = ModelParams(A=FIG2B_MODEL["A"], R=FIG2B_MODEL["R"], lam=FIG2B_MODEL["lam"])
    return simulate_model(params, t_end, dt_sample=dt_sample)


def plot_fig2b(
    t: ArrayLike,
    n_left: ArrayLike,
    model_run: Any = None,
    *,
    axes: Sequence[Any] | None = None,
    species_names: Sequence[str] = ("small", "big"),
    gamma: float | None = 0.58,
) -> Any:
    """Paper Fig. 2b: ``n_1^L(t), n_2^L(t)`` of the simulation beside the model's ``n, m``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Simulation sample times.
    n_left : array_like, shape (n, 2)
        Simulation fractions in box L (small, big).
    model_run : ModelRun, optional
        The model's trajectory; default [`model_fig2b`][granular_clock.plots.paper.model_fig2b].
    axes : pair of Axes, optional
        Where to draw (simulation, model); default a new figure.
    species_names : sequence of str
    gamma : float, optional
        The simulation's ``gamma``, for the title.

    Returns
    -------
    matplotlib Figure
    """
    import matplotlib.pyplot as plt

    if model_run is None:
        model_run = model_fig2b()
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    else:
        fig = axes[0].figure
    ax_sim, ax_model = axes
    t = np.asarray(t, dtype=float)
    x = np.asarray(n_left, dtype=float)
    for s in range(x.shape[1]):
        ax_sim.plot(t, x[:, s], color=species_color(s), lw=0.9,
                    label=rf"${_species_symbol(s)}$ ({species_names[s]})")
    ax_sim.axhline(0.5, color="0.6", lw=0.6, ls=":")
    ax_sim.set_xlabel(_TIME_LABEL)
    ax_sim.set_ylabel(r"fraction in box L, $n_i^L$")
    ax_sim.set_ylim(-0.02, 1.02)
    ax_sim.set_xlim(t[0], t[-1])
    ax_sim.legend(fontsize=8, frameon=False, loc="upper right", ncol=2)
    ax_sim.set_title("event-driven simulation" + (rf", $\gamma = {gamma:g}$"
                                                 if gamma is not None else ""), fontsize=10)
    ax_model.plot(model_run.t, model_run.n, color=species_color(0), lw=1.2,
                  label=r"$n$ (small)")
    ax_model.plot(model_run.t, model_run.m, color=species_color(1), lw=1.2,
                  label=r"$m$ (big)")
    ax_model.axhline(0.5, color="0.6", lw=0.6, ls=":")
    ax_model.set_xlabel(r"time $t$ [model units]")
    ax_model.set_ylabel(r"fraction in box L, $n$, $m$")
    ax_model.set_ylim(-0.02, 1.02)
    ax_model.set_xlim(model_run.t[0], model_run.t[-1])
    ax_model.legend(fontsize=8, frameon=False, loc="upper right", ncol=2)
    p = model_run.params
    ax_model.set_title(rf"model, $\lambda = {p.lam:g}$, $R = {p.R:g}$, $A = {p.A:g}$",
                       fontsize=10)
    return fig


# ---------------------------------------------------------------------------- Fig. 3
def model_fig3(
    bifurcation: Mapping[str, Any] | None = None, phase: Mapping[str, Any] | None = None
) -> tuple[Any, Any]:
    """The model's diagrams of Fig. 3: bifurcation in ``A`` (``lam = 0.1, R = 3``), phase.

    Parameters
    ----------
    bifurcation : mapping, optional
        Keyword arguments of
        [`granular_clock.model.bifurcation.bifurcation_diagram`][granular_clock.model.bifurcation.bifurcation_diagram]
        (``n_A``, ``A_min``, ``A_max``, ``locate_transition``...).
    phase : mapping, optional
        Keyword arguments of
        [`granular_clock.model.phase_diagram.phase_diagram`][granular_clock.model.phase_diagram.phase_diagram]
        (``n_R``, ``n_A``, ``R_range``, ``A_range``, ``t_end``...).

    Returns
    -------
    (BifurcationDiagram, PhaseDiagram)
    """
    from granular_clock.model.bifurcation import bifurcation_diagram
    from granular_clock.model.phase_diagram import phase_diagram

    bifurcation_kwargs = {"R": 3.0, "lam": 0.1, **dict(bifurcation or {})}
    phase_kwargs = {"lam": 0.1, **dict(phase or {})}
    return bifurcation_diagram(**bifurcation_kwargs), phase_diagram(**phase_kwargs)


def plot_fig3(
    diagrams: tuple[Any, Any] | None = None,
    *,
    axes: Sequence[Any] | None = None,
    bifurcation: Mapping[str, Any] | None = None,
    phase: Mapping[str, Any] | None = None,
) -> Any:
    """Paper Fig. 3: the model's (a) bifurcation diagram in ``A`` and (b) phase diagram.

    The diagrams are computed by [`model_fig3`][granular_clock.plots.paper.model_fig3] (unless
    given) and drawn by
    [`plot_bifurcation_diagram`][granular_clock.plots.model.plot_bifurcation_diagram] and
    [`plot_phase_diagram`][granular_clock.plots.model.plot_phase_diagram].

    Parameters
    ----------
    diagrams : (BifurcationDiagram, PhaseDiagram), optional
        Precomputed diagrams; default [`model_fig3`][granular_clock.plots.paper.model_fig3] of
        ``bifurcation`` and ``phase``.
    axes : pair of Axes, optional
        Where to draw; default a new figure.
    bifurcation, phase : mapping, optional
        Keyword arguments of the two computations (see
        [`model_fig3`][granular_clock.plots.paper.model_fig3]).

    Returns
    -------
    matplotlib Figure
        ``fig.diagrams`` holds the two diagrams.
    """
    import matplotlib.pyplot as plt

    from granular_clock.plots.model import plot_bifurcation_diagram, plot_phase_diagram

    if diagrams is None:
        diagrams = model_fig3(bifurcation, phase)
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    else:
        fig = axes[0].figure
    bifurcation_diagram, phase_diagram = diagrams
    plot_bifurcation_diagram(bifurcation_diagram, ax=axes[0])
    plot_phase_diagram(phase_diagram, ax=axes[1])
    # the paper's notation on top of the model engineer's drawing
    axes[0].set_xlabel(r"energy parameter $A$")
    axes[0].set_ylabel(r"$n$ (fraction of small discs in box L)")
    axes[0].set_title(rf"(a) bifurcation diagram, $\lambda = {bifurcation_diagram.lam:g}$, "
                      rf"$R = {bifurcation_diagram.R:g}$", fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:  # away from the symmetric branch at n = 1/2
        axes[0].legend(handles, labels, fontsize=7, loc="lower right", framealpha=0.9)
    axes[1].set_xlabel(r"$R$")
    axes[1].set_ylabel(r"energy parameter $A$")
    axes[1].set_title(rf"(b) phase diagram, $\lambda = {phase_diagram.lam:g}$ "
                      "(from the Fig. 1a start)", fontsize=10)
    fig.diagrams = diagrams  # type: ignore[attr-defined]
    return fig
