"""The studies' figures, drawn from what each study records (not part of the package; see
docs/studies.md).  Only matplotlib here: the figure tests draw these on synthetic data
without importing the engine.

Labels in the package's reduced units as mathtext, as in its own figures
(``granular_clock.plots.style``): ``quantity / unit``, times in ``sqrt(sigma_1/g)``,
lengths in ``sigma_1``, temperatures in ``m g sigma_1``, frequencies in ``sqrt(g/sigma_1)``;
log axes with the ticks of ``granular_clock.plots.style.log_axis`` (the default's
scientific minor tick labels overlapped on the one-decade ``gamma`` axes)."""

from __future__ import annotations

import numpy as np

from granular_clock.plots.style import GAMMA, TEMPERATURE_UNIT, TIME, log_axis

#: a frequency's unit, as in granular_clock.plots.paper
FREQUENCY_UNIT = r"\sqrt{g/\sigma_1}"


def eggers_figure(rows, traces, *, N, hole, alpha):
    """Eggers's box: ``epsilon`` against ``gamma`` (``rows``: dicts with ``gamma``,
    ``epsilon``) and ``n_L(t)`` (``traces``: ``gamma -> (t, n_L)``)."""
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax1.plot([r["gamma"] for r in rows], [r["epsilon"] for r in rows], "o-")
    log_axis(ax1, "x")
    ax1.axhline(0.5 / np.sqrt(N), color="k", ls="--", lw=0.8,
                label=r"$1/(2\sqrt{N})$: a symmetric state's spread")
    ax1.set_xlabel(GAMMA)
    ax1.set_ylabel(r"$\langle|n_L - 1/2|\rangle$ (second half of each run)")
    ax1.set_ylim(0, 0.5)
    ax1.legend(fontsize=8)
    ax1.set_title(rf"Eggers's box: $N = {N}$, hole at $y = {hole[0]:g}$-${hole[1]:g}$, "
                  rf"$\alpha = {alpha}$", fontsize=10)
    for gamma, (t, n_l) in traces.items():
        ax2.plot(t, n_l, lw=0.7, label=rf"$\gamma = {gamma}$")
    ax2.set_ylim(0, 1)
    ax2.set_xlabel(TIME)
    ax2.set_ylabel(r"$n_L$")
    ax2.legend(fontsize=8)
    return fig


def three_compartments_figure(rows, t, occ, *, N, windows, alpha):
    """Three compartments: the fullest share against ``gamma``, down and up (``rows``:
    dicts with ``direction``, ``gamma``, ``fullest_share``), and the occupancies
    ``occ`` [T, 3] against ``t`` over the whole sweep."""
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    down = [r for r in rows if r["direction"] == "down"]
    up = [r for r in rows if r["direction"] == "up"]
    ax1.plot([r["gamma"] for r in down], [r["fullest_share"] for r in down], "v-",
             label=r"$\gamma$ swept down")
    ax1.plot([r["gamma"] for r in up], [r["fullest_share"] for r in up], "^--",
             label=r"$\gamma$ swept up")
    log_axis(ax1, "x")
    ax1.axhline(1 / 3, color="k", lw=0.8, ls=":")
    ax1.set_ylim(0.25, 1.0)
    ax1.set_xlabel(GAMMA)
    ax1.set_ylabel("share of the fullest compartment")
    ax1.legend(fontsize=8)
    ax1.set_title(rf"three compartments: $N = {N}$, windows at $y = {windows[0]:g}$-"
                  rf"${windows[1]:g}$, $\alpha = {alpha}$", fontsize=10)
    for c in range(occ.shape[1]):
        ax2.plot(t, occ[:, c], lw=0.6, label=f"compartment {c}")
    ax2.set_xlabel(TIME + " (steps of the sweep)")
    ax2.set_ylabel("occupancy")
    ax2.legend(fontsize=8)
    return fig


def vibrating_figure(thermal, vibrating, *, species, gamma, a_star, frequency, floor_gamma,
                     amplitudes, calibration, slope, intercept, thermal_floor_temperature,
                     layer):
    """The two floors' ``n_L(t)`` (``thermal``, ``vibrating``: records with ``t`` and
    ``occupancy`` [T, S, K]) and the calibration ``T_floor(a)`` with its power-law fit."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), constrained_layout=True)
    vibrating_title = (rf"vibrating floor, $a = {a_star:.3g}\ \sigma_1$, "
                       rf"$f = {frequency:g}\ {FREQUENCY_UNIT}$ ($\Gamma = {floor_gamma:.3g}$)")
    for ax, rec, label in ((axes[0], thermal, rf"thermal floor, $\gamma = {gamma}$"),
                           (axes[1], vibrating, vibrating_title)):
        for k, name in enumerate(species):
            ax.plot(rec["t"], rec["occupancy"][:, k, 0], lw=0.7, label=name)
        ax.set_ylim(0, 1)
        ax.set_ylabel("fraction in box L")
        ax.set_title(label, fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel(TIME)
    ax = axes[2]
    ax.plot(amplitudes, calibration, "o", label="calibration runs")
    aa = np.geomspace(min(amplitudes), max(amplitudes), 50)
    ax.plot(aa, np.exp(intercept) * aa ** slope, "-", lw=0.8,
            label=rf"fit $\propto a^{{{slope:.2f}}}$")
    ax.axhline(thermal_floor_temperature, color="k", lw=0.8, ls="--",
               label=rf"thermal floor, $\gamma = {gamma}$")
    ax.axvline(a_star, color="C3", lw=0.8, ls=":", label=rf"$a^* = {a_star:.3g}$")
    log_axis(ax, "both")
    ax.set_xlabel(rf"plate amplitude $a\ /\ \sigma_1$ ($f = {frequency:g}\ {FREQUENCY_UNIT}$)")
    ax.set_ylabel(rf"$T_\mathrm{{floor}}\ /\ {TEMPERATURE_UNIT}$")
    ax.set_title(rf"calibration: the temperature within ${layer:g}\ \sigma_1$ of the floor",
                 fontsize=10)
    ax.legend(fontsize=8)
    return fig


def gluing_figure(big, small, fit_big, fit_small, *, per, nu, fold_A, R, lam):
    """The model's unstable cycles at ``R``, ``lam``: period against ``A``, period against
    ``ln(1/delta)`` with the predicted slopes, ``A`` against ``delta^(1 + nu)`` with the
    extrapolation to the homoclinic ``A*``.  ``big``, ``small``: ``(A, T, delta,
    passages)`` of each branch; ``fit_big``, ``fit_small``: their fits (``slope``,
    ``A_star``, ``K``); ``per = 1/lambda_u + 1/lambda_s``, ``nu = lambda_s/lambda_u``.
    Times are the model's own unit, not the simulation's; ``lam`` is written as the Greek
    lambda."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for (A, T, d, _), name, col in ((big, "big (symmetric, past the fold)", "C3"),
                                    (small, "small (asymmetric Hopf)", "C0")):
        ax[0].plot(A, T, ".-", color=col, label=name)
        ax[1].plot(np.log(1 / d), T, ".", color=col, label=name)
        near = d < 0.12
        ax[2].plot(d[near] ** (1 + nu), A[near], ".", color=col, label=name)
    xs = np.linspace(*ax[1].get_xlim(), 2)
    for f, k, col in ((fit_big, 2, "C3"), (fit_small, 1, "C0")):
        sel = (big if k == 2 else small)
        i = -1
        c0 = sel[1][i] - k * per * np.log(1 / sel[2][i])
        ax[1].plot(xs, c0 + k * per * xs, "--", color=col, lw=0.8,
                   label=rf"slope ${k}\,(1/\lambda_u + 1/\lambda_s) = {k * per:.1f}$ "
                         f"(fit {f['slope']:.1f})")
        z = np.linspace(0, 0.06 ** (1 + nu), 2)
        ax[2].plot(z, f["A_star"] + f["K"] * z, "--", color=col, lw=0.8,
                   label=rf"$A^* = {f['A_star']:.5f}$")
    ax[0].axvline(fold_A, color="k", lw=0.6, ls=":")
    ax[0].set(xlabel=r"$A$", ylabel=r"period $T$ (model time)",
              title=rf"unstable cycles, $R = {R:g}$, $\lambda = {lam:g}$")
    ax[1].set(xlabel=r"$\ln(1/\delta)$, $\delta$: closest distance to the symmetric saddle",
              ylabel=r"$T$", title="saddle passages")
    ax[2].set(xlabel=r"$\delta^{1 + \nu}$", ylabel=r"$A$",
              title=r"extrapolation to the homoclinic $A^*$")
    for a in ax:
        a.legend(fontsize=7)
    fig.tight_layout()
    return fig
