"""The studies' figures, drawn from what each study records (not part of the package; see
docs/studies.md).  Only matplotlib here: the figure tests draw these on synthetic data
without importing the engine."""

from __future__ import annotations

import numpy as np


def eggers_figure(rows, traces, *, N, hole, alpha):
    """Eggers's box: ``epsilon`` against ``gamma`` (``rows``: dicts with ``gamma``,
    ``epsilon``) and ``n_L(t)`` (``traces``: ``gamma -> (t, n_L)``)."""
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax1.semilogx([r["gamma"] for r in rows], [r["epsilon"] for r in rows], "o-")
    ax1.axhline(0.5 / np.sqrt(N), color="k", ls="--", lw=0.8,
                label="1/(2 sqrt N): a symmetric state's spread")
    ax1.set_xlabel("gamma (driving)")
    ax1.set_ylabel("<|n_L - 1/2|> (second half of each run)")
    ax1.set_ylim(0, 0.5)
    ax1.legend(fontsize=8)
    ax1.set_title(f"Eggers's box: N = {N}, hole {hole[0]:g}-{hole[1]:g}, alpha = {alpha}",
                  fontsize=10)
    for gamma, (t, n_l) in traces.items():
        ax2.plot(t, n_l, lw=0.7, label=f"gamma = {gamma}")
    ax2.set_ylim(0, 1)
    ax2.set_xlabel("t [sqrt(sigma1/g)]")
    ax2.set_ylabel("n_L")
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
    ax1.semilogx([r["gamma"] for r in down], [r["fullest_share"] for r in down], "v-",
                 label="gamma swept down")
    ax1.semilogx([r["gamma"] for r in up], [r["fullest_share"] for r in up], "^--",
                 label="gamma swept up")
    ax1.axhline(1 / 3, color="k", lw=0.8, ls=":")
    ax1.set_ylim(0.25, 1.0)
    ax1.set_xlabel("gamma (driving)")
    ax1.set_ylabel("share of the fullest compartment")
    ax1.legend(fontsize=8)
    ax1.set_title(f"three compartments: N = {N}, windows {windows[0]:g}-{windows[1]:g}, "
                  f"alpha = {alpha}", fontsize=10)
    for c in range(occ.shape[1]):
        ax2.plot(t, occ[:, c], lw=0.6, label=f"compartment {c}")
    ax2.set_xlabel("t [sqrt(sigma1/g)] (steps of the sweep)")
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
    for ax, rec, label in ((axes[0], thermal, f"thermal floor, gamma = {gamma}"),
                           (axes[1], vibrating, f"vibrating floor, a = {a_star:.3g}, "
                                                f"f = {frequency} (Gamma = {floor_gamma:.3g})")):
        for k, name in enumerate(species):
            ax.plot(rec["t"], rec["occupancy"][:, k, 0], lw=0.7, label=name)
        ax.set_ylim(0, 1)
        ax.set_ylabel("fraction in box L")
        ax.set_title(label, fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("t [sqrt(sigma1/g)]")
    ax = axes[2]
    ax.loglog(amplitudes, calibration, "o", label="calibration runs")
    aa = np.geomspace(min(amplitudes), max(amplitudes), 50)
    ax.loglog(aa, np.exp(intercept) * aa ** slope, "-", lw=0.8, label=f"fit ~ a^{slope:.2f}")
    ax.axhline(thermal_floor_temperature, color="k", lw=0.8, ls="--",
               label=f"thermal floor, gamma = {gamma}")
    ax.axvline(a_star, color="C3", lw=0.8, ls=":", label=f"a* = {a_star:.3g}")
    ax.set_xlabel(f"plate amplitude a [sigma1] (f = {frequency})")
    ax.set_ylabel(f"T within {layer:g} sigma1 of the floor")
    ax.legend(fontsize=8)
    return fig
