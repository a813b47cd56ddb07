"""Figure of an analysed signal: ``n_left(t)`` with its stationary part, and spectra."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from granular_clock.analysis.signals import as_signal
from granular_clock.analysis.spectrum import Spectrum
from granular_clock.analysis.stationary import stationary_part


def plot_signal_analysis(
    t: ArrayLike,
    n_left: ArrayLike,
    *,
    t_min: float | None = None,
    species_names: Sequence[str] | None = None,
    path: str | Path | None = None,
) -> Any:
    """Two panels: the fractions in box L (transient greyed) and their spectra.

    Parameters
    ----------
    t : array_like, shape (n,)
    n_left : array_like, shape (n, S)
    t_min : float, optional
        Start of the stationary part; default automatic.
    species_names : sequence of str, optional
    path : str or Path, optional
        If given, the figure is saved there (format from the suffix) and closed.

    Returns
    -------
    matplotlib Figure
    """
    import matplotlib.pyplot as plt

    t_all, x_all, _ = as_signal(t, n_left)
    ts, xs, t_start = stationary_part(t_all, x_all, t_min=t_min)
    names = list(species_names) if species_names else [f"species {s}" for s in range(xs.shape[1])]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), constrained_layout=True)
    peaks = []
    for s in range(x_all.shape[1]):
        top.plot(t_all, x_all[:, s], lw=0.7, label=names[s], color=f"C{s}")
        spectrum = Spectrum().compute(ts, xs[:, s])
        positive = spectrum.power > 0
        bottom.semilogy(spectrum.frequency[positive], spectrum.power[positive], lw=0.8,
                        color=f"C{s}", label=f"{names[s]}: period {spectrum.peak_period:.4g}")
        peaks.append(spectrum.peak_frequency)
    finite = [f for f in peaks if f == f]
    if finite:
        bottom.set_xlim(0, min(spectrum.frequency[-1], 5 * max(finite)))
    top.axvspan(t_all[0], t_start, color="0.85", label="transient")
    top.axhline(0.5, color="k", lw=0.5)
    top.set_xlabel(r"$t$ [$(\sigma_1/g)^{1/2}$]")
    top.set_ylabel("fraction in box L")
    top.legend(frameon=False, ncol=3)
    bottom.set_xlabel(r"frequency [$(g/\sigma_1)^{1/2}$]")
    bottom.set_ylabel("power spectral density")
    bottom.legend(frameon=False)
    if path is not None:
        fig.savefig(path)
        plt.close(fig)
    return fig
