"""Regime classifier: homogeneous, periodic, intermittent or asymmetric.

The criteria (full text and justification in ``docs/analysis.md``) are applied to
the stationary part, in this order; the first that holds wins.

1. **periodic** -- every species oscillates: the autocorrelation of its smoothed
   signal (the moving average of ``cycles``) dips to ``rho <= acf_dip`` (-0.4) somewhere in lags
   ``[P/4, 3P/4]``, ``P`` the spectral peak period; it makes at least ``min_cycles`` (6) cycles
   whose durations have a coefficient of variation ``<= max_period_cv`` (0.5); and its oscillation
   amplitude is ``>= min_oscillation_amplitude`` (0.1).
2. **asymmetric** -- some species has ``|<n> - 1/2| >= asymmetry`` (0.15) and no
   species with ``A_asym >= asymmetry`` switches side (see below): a species that
   hovers about 1/2, whose noise may carry it briefly across both sides, does not
   make a frozen state intermittent.
3. **intermittent** -- some species with ``A_asym >= asymmetry`` switches side at
   least ``min_switches`` (1) times.
4. **homogeneous** -- anything else: no clear oscillation, offset or switching.

A *side* is ``s(t) - 1/2 >= +asymmetry`` or ``<= -asymmetry`` for ``s`` the moving
average of the signal over ``n / 200`` samples; a *switch* is going from one side
to the other (time spent in between does not count).

Why these numbers for ``N = 600`` (500 small + 100 big discs): a homogeneous state
has binomial fluctuations of standard deviation ``sqrt(0.25 / N_s)``, 0.022 and
0.05, so ``A_asym`` (``0.8`` of that) is 0.018 and 0.040.  The asymmetry threshold
0.15 is 3.75 times the big discs' homogeneous ``A_asym`` and 7 standard deviations
of a single small-disc sample; after the side smoothing (window ~ 10 or more
samples) a homogeneous signal never reaches it.  White or red (relaxational)
noise has ``rho >= 0`` up to an estimation error ``~ sqrt(tau_c / T)``; a
telegraph signal (exponential residence times) of 12 to 50 switches per record
reached ``rho = -0.2`` (median) to -0.54 (worst of 40), a clock whose period
wanders by 30 % ``rho = -0.7`` (median) to -0.5 (worst of 40, ten cycles).
Exponential residence times give a cycle CV near ``1/sqrt(2) = 0.71`` (0.57
measured after smoothing), a clock wandering by 15--30 % gives 0.15--0.3: 0.5
separates them, and six cycles make the CV meaningful (the preliminary study asks for ten
per measurement).  An oscillation amplitude of 0.1 is 4.5 (2) binomial standard
deviations of the small (big) discs, above the noise-driven quasi-cycles of a
homogeneous state.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.analysis.amplitudes import asymmetry_amplitude
from granular_clock.analysis.correlation import autocorrelation
from granular_clock.analysis.cycles import find_cycles, moving_average
from granular_clock.analysis.signals import as_signal
from granular_clock.analysis.spectrum import Spectrum
from granular_clock.analysis.stationary import stationary_part
from granular_clock.errors import UserInputError

#: The four regimes, in the paper's order of falling energy input.
REGIMES = ("homogeneous", "periodic", "intermittent", "asymmetric")

#: The verdict of
#: [`analyze_signal`][granular_clock.analysis.summary.analyze_signal]
#: on a record too short for any of the four (its ``reason`` says why).
TOO_SHORT = "too short to classify"

#: Side smoothing: moving average over this fraction of the stationary record.
SIDE_SMOOTHING_FRACTION = 1.0 / 200.0


@dataclass(frozen=True)
class RegimeThresholds:
    """Thresholds of [`classify`][granular_clock.analysis.regimes.classify] (defaults justified in
    the module docstring).

    Parameters
    ----------
    asymmetry : float
        Offset from 1/2 of an asymmetric state, of ``A_asym``, and of a side.
    acf_dip : float
        Autocorrelation at about half a period must be at most this (< 0).
    min_cycles : int
        Fewest complete cycles for a periodic signal.
    max_period_cv : float
        Largest coefficient of variation of the cycle durations of a periodic signal.
    min_oscillation_amplitude : float
        Smallest oscillation amplitude of each species of a periodic signal.
    min_switches : int
        Fewest side switches of an intermittent signal.
    """

    asymmetry: float = 0.15
    acf_dip: float = -0.4
    min_cycles: int = 6
    max_period_cv: float = 0.5
    min_oscillation_amplitude: float = 0.1
    min_switches: int = 1

    def __post_init__(self) -> None:
        if not 0 < self.asymmetry < 0.5:
            raise UserInputError(f"asymmetry must be in (0, 0.5), got {self.asymmetry!r}")
        if not -1 < self.acf_dip < 0:
            raise UserInputError(f"acf_dip must be in (-1, 0), got {self.acf_dip!r}")
        if self.min_cycles < 2:
            raise UserInputError(f"min_cycles must be >= 2, got {self.min_cycles!r}")
        if not self.max_period_cv > 0:
            raise UserInputError(f"max_period_cv must be > 0, got {self.max_period_cv!r}")
        if not self.min_oscillation_amplitude > 0:
            raise UserInputError(
                "min_oscillation_amplitude must be > 0, got "
                f"{self.min_oscillation_amplitude!r}"
            )
        if self.min_switches < 1:
            raise UserInputError(f"min_switches must be >= 1, got {self.min_switches!r}")


@dataclass(frozen=True)
class SpeciesCriteria:
    """The measured quantities the classifier looks at, for one species."""

    mean_offset: float
    asymmetry_amplitude: float
    peak_period: float
    acf_dip: float
    cycles: int
    period_cv: float
    oscillation_amplitude: float
    switches: int
    oscillating: bool


@dataclass(frozen=True)
class RegimeCriteria:
    """Outcome of [`regime_criteria`][granular_clock.analysis.regimes.regime_criteria]: the regime
    and the evidence for it."""

    regime: str
    species: tuple[SpeciesCriteria, ...]
    thresholds: RegimeThresholds = field(default_factory=RegimeThresholds)

    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict``; NaN becomes ``None`` so that it is JSON-ready."""
        def clean(value: Any) -> Any:
            if isinstance(value, float) and not math.isfinite(value):
                return None
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            if isinstance(value, list | tuple):
                return [clean(v) for v in value]
            return value

        return clean(asdict(self))


def count_switches(signal: ArrayLike, threshold: float, window: int) -> int:
    """Side switches of a signal: passages from ``>= 1/2 + threshold`` to ``<= 1/2 - threshold``
    or back, after a moving average over ``window`` samples.

    Parameters
    ----------
    signal : array_like, shape (n,)
    threshold : float
    window : int

    Returns
    -------
    int
    """
    smooth = moving_average(signal, window) - 0.5
    side = np.where(smooth >= threshold, 1, np.where(smooth <= -threshold, -1, 0))
    visited = side[side != 0]
    return int(np.count_nonzero(np.diff(visited)))


def _acf_dip(signal: NDArray[np.float64], period_samples: float, window: int) -> float:
    """Lowest autocorrelation of the smoothed signal over lags ``[P/4, 3P/4]``."""
    if not (math.isfinite(period_samples) and period_samples > 0):
        return math.nan
    smooth = moving_average(signal, window)
    last = int(np.floor(0.75 * period_samples))
    first = int(np.ceil(0.25 * period_samples))
    if last >= smooth.size or last < first:
        return math.nan
    rho = autocorrelation(smooth, last)
    return float(np.min(rho[first:])) if np.all(np.isfinite(rho)) else math.nan


def species_criteria(
    t: NDArray[np.float64], signal: NDArray[np.float64], thresholds: RegimeThresholds
) -> SpeciesCriteria:
    """Measure the classifier's quantities on one species' stationary signal."""
    spectrum = Spectrum().compute(t, signal)
    cycles = find_cycles(t, signal, period=spectrum.peak_period)
    dt = float(t[1] - t[0])
    dip = _acf_dip(signal, spectrum.peak_period / dt, cycles.window)
    window = max(1, int(signal.size * SIDE_SMOOTHING_FRACTION))
    amplitude = cycles.amplitude
    oscillating = bool(
        math.isfinite(dip)
        and dip <= thresholds.acf_dip
        and cycles.count >= thresholds.min_cycles
        and cycles.period_cv <= thresholds.max_period_cv
        and amplitude >= thresholds.min_oscillation_amplitude
    )
    return SpeciesCriteria(
        mean_offset=float(signal.mean() - 0.5),
        asymmetry_amplitude=float(asymmetry_amplitude(signal)[0]),
        peak_period=float(spectrum.peak_period),
        acf_dip=dip,
        cycles=cycles.count,
        period_cv=float(cycles.period_cv),
        oscillation_amplitude=float(amplitude),
        switches=count_switches(signal, thresholds.asymmetry, window),
        oscillating=oscillating,
    )


def regime_criteria(
    t: ArrayLike,
    n_left: ArrayLike,
    *,
    t_min: float | None = None,
    thresholds: RegimeThresholds | None = None,
    stationary: bool = False,
) -> RegimeCriteria:
    """Classify a signal and return the measured evidence.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times.
    n_left : array_like, shape (n,) or (n, S)
        Fractions of each species in box L.
    t_min : float or None
        Start of the stationary part; ``None``: automatic
        ([`transient_end`][granular_clock.analysis.stationary.transient_end]).
    thresholds : RegimeThresholds or None
        ``None``: the defaults.
    stationary : bool
        ``True`` if ``t, n_left`` are already the stationary part (``t_min`` is
        then ignored).

    Returns
    -------
    RegimeCriteria
    """
    thresholds = RegimeThresholds() if thresholds is None else thresholds
    if stationary:
        ts, xs, _ = as_signal(t, n_left)
    else:
        ts, xs, _ = stationary_part(t, n_left, t_min=t_min)
    per_species = tuple(species_criteria(ts, xs[:, s], thresholds) for s in range(xs.shape[1]))
    a = thresholds.asymmetry
    if all(c.oscillating for c in per_species):
        regime = "periodic"
    elif any(abs(c.mean_offset) >= a for c in per_species) and all(
        c.switches == 0 for c in per_species if c.asymmetry_amplitude >= a
    ):
        regime = "asymmetric"
    elif any(
        c.switches >= thresholds.min_switches and c.asymmetry_amplitude >= a
        for c in per_species
    ):
        regime = "intermittent"
    else:
        regime = "homogeneous"
    return RegimeCriteria(regime=regime, species=per_species, thresholds=thresholds)


def classify(
    t: ArrayLike,
    n_left: ArrayLike,
    *,
    t_min: float | None = None,
    thresholds: RegimeThresholds | None = None,
) -> str:
    """Regime of a signal: ``"homogeneous"``, ``"periodic"``, ``"intermittent"`` or
    ``"asymmetric"``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times.
    n_left : array_like, shape (n,) or (n, S)
        Fractions of each species in box L (S = 2: small, big).
    t_min : float or None
        Start of the stationary part; ``None``: automatic.
    thresholds : RegimeThresholds or None
        ``None``: the defaults.

    Returns
    -------
    str
        One of ``REGIMES``; [`regime_criteria`][granular_clock.analysis.regimes.regime_criteria]
        also returns the evidence.
    """
    return regime_criteria(t, n_left, t_min=t_min, thresholds=thresholds).regime
