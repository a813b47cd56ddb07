"""Figures of the four-variable model (paper Figs. 2b right, 3a, 3b; noise).

Every function takes an optional matplotlib ``ax`` and returns it.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _axes(ax: Any = None) -> Any:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 4.0))
    return ax


def plot_time_series(run: Any, ax: Any = None, *, t_min: float = 0.0) -> Any:
    """``n(t)`` and ``m(t)`` of a [`ModelRun`][granular_clock.model.integrate.ModelRun] (Fig. 2b,
    right)."""
    ax = _axes(ax)
    sel = run.t >= t_min
    y = run.y if run.y.ndim == 2 else run.y[0]
    ax.plot(run.t[sel], y[sel, 0], label="n (small, box L)")
    ax.plot(run.t[sel], y[sel, 1], label="m (big, box L)")
    p = run.params
    ax.set_xlabel("t")
    ax.set_ylabel("fraction in box L")
    noise = f", D={run.D:g}" if run.D else ""
    ax.set_title(f"model: A={p.A:g}, R={p.R:g}, lam={p.lam:g}{noise}")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="upper right")
    return ax


def plot_bifurcation_diagram(diagram: Any, ax: Any = None) -> Any:
    """Fig. 3a: fixed-point branches (stable solid, unstable dashed) and cycle extrema of ``n``."""
    ax = _axes(ax)
    A = diagram.A
    sym_stable = np.array([row["symmetric_stable"] for row in diagram.rows()])
    ax.plot(A, np.where(sym_stable, 0.5, np.nan), "k-", lw=2, label="symmetric, stable")
    ax.plot(A, np.where(~sym_stable, 0.5, np.nan), "k--", lw=1, label="symmetric, unstable")
    b = diagram.branch
    if b is not None:
        for n_vals in (b.states[:, 0], 1 - b.states[:, 0]):
            ax.plot(b.A, np.where(b.stable, n_vals, np.nan), "C3-", lw=2)
            ax.plot(b.A, np.where(~b.stable, n_vals, np.nan), "C3--", lw=1)
        ax.plot([], [], "C3-", label="asymmetric, stable")
        ax.plot([], [], "C3--", label="asymmetric, unstable")
    rows = diagram.rows()
    cyc_A = [r["A"] for r in rows if r["period"] is not None]
    amp = [r["amplitude_n"] for r in rows if r["period"] is not None]
    if cyc_A:
        ax.plot(cyc_A, 0.5 + np.array(amp), "C0o", ms=3,
                label="cycle by integration: 1/2 ± amplitude of n")
        ax.plot(cyc_A, 0.5 - np.array(amp), "C0o", ms=3)
    for name, colour in (("symmetric", "C0"), ("asymmetric", "C4")):
        br = getattr(diagram, "cycle_branches", {}).get(name)
        if br is None:
            continue
        centre = np.array([0.5 * (c.orbit.X[:, 0].max() + c.orbit.X[:, 0].min())
                           for c in br.points])
        if name == "symmetric":
            centre = np.full(len(br.points), 0.5)
        amp_b = br.amplitude[:, 0]
        st = br.stable
        for sgn in (1, -1):
            y = centre + sgn * amp_b
            ax.plot(br.p, np.where(st, y, np.nan), "-", color=colour, lw=1.5)
            ax.plot(br.p, np.where(~st, y, np.nan), ":", color=colour, lw=1.2)
            if name == "asymmetric":  # the mirror cycles around the other asymmetric state
                ax.plot(br.p, np.where(~st, 1 - y, np.nan), ":", color=colour, lw=1.2)
        ax.plot([], [], ":", color=colour, label=f"cycles from the {name} Hopf point "
                "(continuation; solid stable, dotted unstable)")
        for sp in br.special:
            ax.plot([sp.point.p], [0.5 + sp.point.amplitude[0] if name == "symmetric"
                                   else centre[sp.index] + sp.point.amplitude[0]],
                    "k*", ms=6)
    for p in diagram.points:
        ax.axvline(p.A, color="0.7", lw=0.8)
        ax.annotate(f"{p.kind}\n{p.A:.4f}", (p.A, 1.0), fontsize=6, ha="center", va="top")
    if diagram.lower_transition is not None:
        lt = diagram.lower_transition
        ax.axvline(lt.A, color="C2", lw=1)
        ax.annotate(f"end of cycle\n({lt.kind}) {lt.A:.5f}", (lt.A, 0.02), fontsize=6,
                    color="C2", ha="right")
    ax.set_xlabel("A")
    ax.set_ylabel("n")
    ax.set_title(f"bifurcation diagram, R={diagram.R:g}, lam={diagram.lam:g}")
    ax.legend(fontsize=6, loc="center right")
    return ax


def plot_cycle_periods(diagram: Any, ax: Any = None) -> Any:
    """Periods of the continued cycle branches against ``A`` (log scale; solid stable,
    dotted unstable), special points as stars, Hopf points of the fixed points as lines."""
    ax = _axes(ax)
    for name, colour in (("symmetric", "C0"), ("asymmetric", "C4")):
        br = getattr(diagram, "cycle_branches", {}).get(name)
        if br is None:
            continue
        st = br.stable
        ax.plot(br.p, np.where(st, br.T, np.nan), "-", color=colour, lw=1.5,
                label=f"from the {name} Hopf point, stable")
        ax.plot(br.p, np.where(~st, br.T, np.nan), ":", color=colour, lw=1.5,
                label=f"from the {name} Hopf point, unstable")
        for sp in br.special:
            ax.plot([sp.point.p], [sp.point.T], "k*", ms=7)
            ax.annotate(f"{sp.kind} {sp.point.p:.6f}", (sp.point.p, sp.point.T), fontsize=6)
    for p in diagram.points:
        ax.axvline(p.A, color="0.8", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("A")
    ax.set_ylabel("period")
    ax.legend(fontsize=6)
    return ax


def plot_two_parameter(diagram: Any, ax: Any = None) -> Any:
    """Two-parameter curves over the raster phase diagram (regimes from the Fig. 1a start),
    codimension-two points as black diamonds, their names stacked in the lower right corner
    with a line to each (highest ``A`` on top); ``lam`` on a log axis."""
    from matplotlib.colors import ListedColormap

    ax = _axes(ax)
    cmap = ListedColormap(["#d9e8f5", "#f6c85f", "#b0b0b0"])
    if diagram.raster is not None:
        q = np.asarray(diagram.raster["q"])
        A = np.asarray(diagram.raster["A"])

        def edges(c: np.ndarray) -> np.ndarray:  # cell edges around (possibly uneven) centres
            mid = 0.5 * (c[1:] + c[:-1])
            return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])

        qe, Ae = edges(q), edges(A)
        ax.pcolormesh(qe, Ae, np.asarray(diagram.raster["regime"]), cmap=cmap, vmin=-0.5,
                      vmax=2.5, shading="flat")
        for code, name in enumerate(("homogeneous", "periodic", "asymmetric")):
            ax.fill_between([], [], color=cmap(code), label=name)
        ax.set_ylim(Ae[0], Ae[-1])
        ax.set_xlim(qe[0], qe[-1])
    styles = {"hopf-symmetric": ("k-", "Hopf, symmetric state"),
              "pitchfork-symmetric": ("C3-", "pitchfork, symmetric state"),
              "hopf-asymmetric": ("C4--", "Hopf, asymmetric states"),
              "LPC": ("C0-", "fold of cycles")}
    for c in diagram.curves:
        style, label = styles.get(c.kind.rsplit("-", 1)[0] if c.kind[-1].isdigit() else c.kind,
                                  ("C7:", c.kind))
        if c.q:
            ax.plot(c.q, c.A, style, lw=1.6, label=label)
    # the codimension-two points' names stacked in the lower right corner, 9 points apart,
    # each with a leader line to its diamond: at the points themselves (a few 1e-4 apart
    # near the Bogdanov-Takens point) the names overlapped
    from matplotlib.transforms import offset_copy

    order = sorted(diagram.codim2, key=lambda pt: (-pt["A"], pt["q"]))
    for i, pt in enumerate(order):
        ax.plot([pt["q"]], [pt["A"]], "kD", ms=5)
        place = offset_copy(ax.transAxes, fig=ax.figure, y=9.0 * (len(order) - 1 - i),
                            units="points")
        ax.annotate("/".join(pt["curves"]), (pt["q"], pt["A"]), xytext=(0.98, 0.02),
                    textcoords=place, ha="right", va="bottom", fontsize=6,
                    bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                          "alpha": 0.8},
                    arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.3",
                                "shrinkA": 0, "shrinkB": 3})
    if diagram.parameter == "lam":
        from granular_clock.plots.style import log_axis

        log_axis(ax, "x")  # ticks 1, 2, 5 x 10^k: the default's labels overlap
    fixed = ", ".join(f"{k}={v:g}" for k, v in diagram.fixed.items())
    ax.set_xlabel(diagram.parameter)
    ax.set_ylabel("A")
    ax.set_title(f"bifurcation curves, {fixed}", fontsize=9)
    ax.legend(fontsize=6, loc="upper left")
    return ax


def plot_cycle_branch(branch: Any, axes: Any) -> Any:
    """A cycle branch: amplitude of ``n`` and period against ``A`` (solid stable, dotted
    unstable), special points (LPC, PD, NS) as stars.  ``axes``: two Axes."""
    ax_a, ax_t = axes
    st = branch.stable
    for ax, y, label in ((ax_a, branch.amplitude[:, 0], "amplitude of n"),
                         (ax_t, branch.T, "period")):
        ax.plot(branch.p, np.where(st, y, np.nan), "C0-", lw=1.5, label="stable")
        ax.plot(branch.p, np.where(~st, y, np.nan), "C3:", lw=1.5, label="unstable")
        for sp in branch.special:
            v = sp.point.amplitude[0] if ax is ax_a else sp.point.T
            ax.plot([sp.point.p], [v], "k*", ms=7)
            ax.annotate(f"{sp.kind} {sp.point.p:.6f}", (sp.point.p, v), fontsize=7)
        ax.set_xlabel(branch.parameter)
        ax.set_ylabel(label)
    ax_t.set_yscale("log")
    ax_a.legend(fontsize=7)
    ax_a.set_title(f"cycle branch (end: {branch.end})", fontsize=9)
    return axes


def plot_phase_diagram(diagram: Any, ax: Any = None) -> Any:
    """Fig. 3b: regimes in the ``(R, A)`` plane, with the analytic Hopf line."""
    from matplotlib.colors import ListedColormap

    ax = _axes(ax)
    cmap = ListedColormap(["#d9e8f5", "#f6c85f", "#b0b0b0"])
    dR = diagram.R[1] - diagram.R[0]
    dA = diagram.A[1] - diagram.A[0]
    ax.imshow(diagram.regime, origin="lower", aspect="auto", cmap=cmap, vmin=-0.5, vmax=2.5,
              extent=(diagram.R[0] - dR / 2, diagram.R[-1] + dR / 2,
                      diagram.A[0] - dA / 2, diagram.A[-1] + dA / 2), interpolation="nearest")
    ax.plot(diagram.R, diagram.hopf_A, "k-", lw=1.5, label="Hopf line (analytic)")
    for code, name in enumerate(("homogeneous", "periodic", "asymmetric")):
        ax.fill_between([], [], color=cmap(code), label=name)
    ax.set_xlabel("R")
    ax.set_ylabel("A")
    ax.set_title(f"phase diagram, lam={diagram.lam:g} (from the Fig. 1a start)")
    ax.legend(fontsize=7, loc="upper left")
    return ax


def plot_spectrum(omega: np.ndarray, power: np.ndarray, ax: Any = None, *,
                  omega_deterministic: float | None = None) -> Any:
    """Power spectrum (log scale) with the deterministic frequency marked."""
    ax = _axes(ax)
    sel = omega > 0
    ax.semilogy(omega[sel], power[sel], lw=0.8)
    if omega_deterministic is not None:
        for k in (1, 2, 3):
            ax.axvline(k * omega_deterministic, color="C3", lw=0.6, ls=":")
    ax.set_xlim(0, 6 * omega_deterministic if omega_deterministic else None)
    ax.set_xlabel("angular frequency omega")
    ax.set_ylabel("power of n")
    return ax
