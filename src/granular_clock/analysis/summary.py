"""One call that measures everything:
[`analyze_signal`][granular_clock.analysis.summary.analyze_signal] -> JSON-able dict."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from granular_clock.analysis.amplitudes import asymmetry_amplitude, rms_amplitude
from granular_clock.analysis.cycles import find_cycles
from granular_clock.analysis.phase import phase_lag
from granular_clock.analysis.regimes import TOO_SHORT, RegimeThresholds, regime_criteria
from granular_clock.analysis.signals import MIN_SAMPLES, as_signal
from granular_clock.analysis.spectrum import Spectrum
from granular_clock.analysis.stationary import stationary_part, transient_end
from granular_clock.errors import UserInputError

#: Keys of the boxes along the last axis of ``mean_height``.
SIDES = ("L", "R")


def _number(value: Any) -> float | None:
    """A JSON-ready float: NaN and infinities become ``None``."""
    value = float(value)
    return value if math.isfinite(value) else None


def _species_names(names: Sequence[str] | None, count: int) -> list[str]:
    if names is None:
        return ["small", "big"] if count == 2 else [f"species{s}" for s in range(count)]
    names = [str(name) for name in names]
    if len(names) != count or len(set(names)) != count:
        raise UserInputError(
            f"species_names must be {count} distinct names (one per column), got {names}"
        )
    return names


#: Fewest periods of an oscillation the stationary record must hold for a
#: verdict (and for its period to be reported): the spectrum's lag window is a
#: third of the record, so its resolution is 3 / T and a peak at a period above
#: T / 3 lies below it -- the record's length showing through, not a period.
MIN_PERIODS = 3
#: A swing (``sqrt(2) * std``) counts as a large slow oscillation from this many
#: times ``min_oscillation_amplitude`` (0.1) on: 0.2, above the slow wander of
#: the 100 big discs in 2,000-unit runs of the default system (0.13 at
#: ``gamma = 0.2``, 0.09 at ``gamma = 3``: asymmetric and homogeneous records
#: that must keep their verdict) and below the clocks' 0.3--0.35.
SWING_FACTOR = 2.0


#: Verdicts that claim a state rather than a motion: the record must show the state
#: formed early (`formation_fraction`).
STATE_REGIMES = ("asymmetric", "homogeneous")
#: Slack, in fraction of a species' discs, around the band of the record's second
#: half that a species must have entered to have formed: about one binomial
#: standard deviation of 500 discs at 1/2 (0.022), so that a frozen species whose
#: few discs still leak slowly has formed when it first comes that close.
FORMATION_TOLERANCE = 0.025
#: A state verdict needs the mixture to have formed within this fraction of the
#: record (so that the state is watched for at least four times as long as it took
#: to form).  Measured on the default system from the Fig. 1a start (seed 1-3):
#: at most 0.09 on 2,000-unit runs at gamma = 0.2, 0.3, 1.2 and 3 (frozen and
#: homogeneous states, the 100 big discs still settling for half the record while
#: the 500 small ones hold), 0.33-0.42 on runs of 580 time units or 100,000
#: collisions at gamma = 0.58, 0.7 and 3 (the first half-swing of a clock of period
#: ~2000, a relaxation longer than the record): docs/analysis.md.
MAX_FORMATION = 0.2


def formation_fraction(t: ArrayLike, x: ArrayLike,
                       tolerance: float = FORMATION_TOLERANCE) -> np.ndarray:
    """When each species reached its state, as a fraction of the record (shape [S]).

    The state of a species is the band of its values over the record's second half
    (the 1st to 99th percentile, as `transient_end`
    takes it) widened by ``tolerance``; it formed at the first sample inside.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    low, high = np.percentile(x[t.size // 2 :], (1.0, 99.0), axis=0)
    inside = (x >= low - tolerance) & (x <= high + tolerance)
    span = float(t[-1] - t[0])
    return (t[np.argmax(inside, axis=0)] - t[0]) / span if span > 0 else np.zeros(x.shape[1])


def _too_few_samples(t: ArrayLike, n_left: ArrayLike, t_min: float | None) -> dict | None:
    """``None`` if the record and its stationary part hold
    [`MIN_SAMPLES`][granular_clock.analysis.summary.MIN_SAMPLES] samples; else what is known about
    the shortfall. A ``t_min`` given by the caller that leaves too few samples is not a verdict but
    an error
    ([`stationary_part`][granular_clock.analysis.stationary.stationary_part] raises it)."""
    t_arr = np.asarray(t, dtype=np.float64)
    if t_arr.ndim != 1:
        return None  # as_signal reports the shape
    x = np.asarray(n_left, dtype=np.float64)
    species = 1 if x.ndim == 1 else (x.shape[1] if x.ndim == 2 else 0)
    if t_arr.shape[0] < MIN_SAMPLES:
        return {"samples": int(t_arr.shape[0]), "t_min": None, "t_max": None,
                "species": species, "why": "in the whole record"}
    if t_min is not None:
        return None  # a t_min that leaves too few samples is the caller's error
    t_all, x_all, _ = as_signal(t_arr, n_left)
    start = transient_end(t_all, x_all)
    keep = int(np.count_nonzero(t_all >= start - 1e-9 * max(1.0, abs(start))))
    if keep >= MIN_SAMPLES:
        return None
    return {"samples": keep, "t_min": start, "t_max": float(t_all[-1]),
            "species": x_all.shape[1], "why": f"after t_min = {start:.6g}"}


def _too_short_result(short: dict, species_names: Sequence[str] | None,
                      t_min: float | None) -> dict[str, Any]:
    """The result of a record too short for the estimators: no numbers, a reason."""
    names = _species_names(species_names, short["species"])
    none = {name: None for name in names}
    reason = (f"{short['samples']} samples {short['why']}; the estimators need at least "
              f"{MIN_SAMPLES}: run longer or sample more often")
    return {
        "regime": TOO_SHORT,
        "classified": False,
        "reason": reason,
        "unresolved_period": {},
        "species_names": names,
        "stationary": {"t_min": short["t_min"], "t_max": short["t_max"],
                       "samples": short["samples"], "dt": None, "automatic": t_min is None,
                       "requested_t_min": None if t_min is None else float(t_min)},
        "mean": dict(none), "formation": dict(none), "mixture_formation": None,
        "asymmetry_amplitude": dict(none),
        "oscillation_amplitude": dict(none), "rms_amplitude": dict(none),
        "frequency": dict(none), "period": dict(none), "quality_factor": dict(none),
        "satellite_peaks": {name: [] for name in names},
        "period_spread": {name: {"mean_cycle_period": None, "std": None, "cv": None,
                                 "cycles": 0} for name in names},
        "phase_lag": {name: None for name in names[1:]},
        "regime_criteria": None,
    }


def _stationary_mean(values: np.ndarray) -> np.ndarray:
    with warnings.catch_warnings():  # an empty box has NaN heights throughout
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(values, axis=0)


def analyze_signal(
    t: ArrayLike,
    n_left: ArrayLike,
    *,
    temperature: ArrayLike | None = None,
    mean_height: ArrayLike | None = None,
    species_names: Sequence[str] | None = None,
    t_min: float | None = None,
    thresholds: RegimeThresholds | None = None,
    counts: Sequence[int] | None = None,
) -> dict[str, Any]:
    """Regime, amplitudes, spectrum, cycles and phase lag of a signal, as a dict.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times, in ``sqrt(sigma1/g)``.
    n_left : array_like, shape (n, S)
        Fraction of each species in box L (column 0: small discs ``n``; 1: big ``m``).
    temperature : array_like, shape (n, S), optional
        Granular temperature of each species, in ``m g sigma1``.
    mean_height : array_like, shape (n, S, 2), optional
        Mean height of each species in box L (``[..., 0]``) and R (``[..., 1]``),
        in ``sigma1``; NaN where a box holds none of that species.
    species_names : sequence of str, optional
        One name per column; default ``["small", "big"]`` for two species.
    t_min : float, optional
        Start of the stationary part; default automatic
        ([`transient_end`][granular_clock.analysis.stationary.transient_end]).
    thresholds : RegimeThresholds, optional
        Of the regime classifier.
    counts : sequence of int, optional
        Discs of each species: they weight the species' formation times
        (`formation_fraction`) in the mixture's, which a state verdict needs
        at most `MAX_FORMATION` when ``t_min`` is automatic (default: equal
        weights).  ``analyze``, sweeps and ``reproduce`` pass the run's own numbers.

    Returns
    -------
    dict
        JSON-ready (NaN written as ``None``).  Per-species quantities are dicts
        keyed by species name; quantities relative to the reference species 0
        (``phase_lag``, ``temperature_ratio``, ``vertical_segregation``) are keyed
        by the other species.  Keys: ``regime``, ``species_names``, ``stationary``
        (``t_min``, ``t_max``, ``samples``, ``dt``, ``automatic``), ``mean``,
        ``asymmetry_amplitude``, ``oscillation_amplitude``, ``rms_amplitude``,
        ``frequency``, ``period``, ``quality_factor``, ``satellite_peaks``,
        ``period_spread`` (``mean_cycle_period``, ``std``, ``cv``, ``cycles``),
        ``phase_lag``, ``regime_criteria``, ``formation`` (per species: the fraction
        of the record it took to reach its state), ``mixture_formation`` (those
        weighted by ``counts``); with ``temperature``: ``temperature``,
        ``temperature_ratio``; with ``mean_height``: ``mean_height``
        (``{species: {"L": h, "R": h}}``), ``vertical_segregation`` (height of the
        species above species 0, per box: > 0 means it rides above the small discs).
        See ``docs/analysis.md``.
    """
    automatic = t_min is None
    short = _too_few_samples(t, n_left, t_min)
    if short is not None:
        return _too_short_result(short, species_names, t_min)
    t_all, x_all, dt = as_signal(t, n_left)
    species = x_all.shape[1]
    names = _species_names(species_names, species)
    ts, xs, t_start = stationary_part(t_all, x_all, t_min=t_min)
    keep = slice(t_all.size - ts.size, None)

    criteria = regime_criteria(ts, xs, thresholds=thresholds, stationary=True)
    spectra = [Spectrum().compute(ts, xs[:, s]) for s in range(species)]
    cycles = [
        find_cycles(ts, xs[:, s], period=spectra[s].peak_period) for s in range(species)
    ]
    record = float(ts[-1] - ts[0] + dt)
    limits = criteria.thresholds
    unresolved = {
        name: float(spectra[s].peak_period)
        for s, name in enumerate(names)
        if math.isfinite(spectra[s].peak_period) and spectra[s].peak_period > record / MIN_PERIODS
    }
    regime, reason = criteria.regime, None
    # how far each species swings: the amplitude of a sinusoid of its rms,
    # sqrt(2) std, defined without a complete cycle; a large swing is
    # SWING_FACTOR times the periodic regime's smallest amplitude
    swing = [math.sqrt(2.0) * float(np.std(xs[:, s])) for s in range(species)]
    slow = [name for s, name in enumerate(names) if name in unresolved
            and swing[s] >= SWING_FACTOR * limits.min_oscillation_amplitude]
    if slow:
        name = slow[0]
        regime = TOO_SHORT
        reason = (
            f"the stationary record ({record:.6g} time units) holds fewer than {MIN_PERIODS} "
            f"periods of the swing of {name} (spectral period {unresolved[name]:.4g}, "
            f"half-range {swing[names.index(name)]:.3g}): run longer"
        )

    # a verdict of a state (a fixed offset, or none) needs the state to have formed
    # early in the record: a record still on its way -- the first half-swing of a
    # slow clock, a relaxation longer than the record -- shows no state yet
    weights = (np.ones(species) if counts is None
               else np.asarray([float(c) for c in counts], dtype=np.float64))
    if weights.shape != (species,) or not np.all(weights > 0):
        raise UserInputError(f"counts must be {species} positive numbers (one per column), "
                             f"got {list(counts or [])}")
    formed = formation_fraction(t_all, x_all)
    formation = float(np.dot(formed, weights) / weights.sum())
    if automatic and regime in STATE_REGIMES and formation > MAX_FORMATION:
        slowest = int(np.argmax(formed))
        regime = TOO_SHORT
        reason = (
            f"the mixture took {formation:.0%} of the record to reach its state (weighted "
            f"by disc numbers; {names[slowest]} {formed[slowest]:.0%}): a {criteria.regime} "
            f"state must form within {MAX_FORMATION:.0%} of it to be told from a slow "
            "swing or a relaxation longer than the record: run longer"
        )

    def per_species(values: Sequence[Any] | np.ndarray) -> dict[str, Any]:
        return {name: _number(v) for name, v in zip(names, values, strict=True)}

    def resolved(values: Sequence[Any]) -> dict[str, Any]:
        # a period the record cannot resolve is not reported (never one longer
        # than the record): see "unresolved_period"
        return {name: (None if name in unresolved else _number(v))
                for name, v in zip(names, values, strict=True)}

    result: dict[str, Any] = {
        "regime": regime,
        "classified": regime != TOO_SHORT,
        "reason": reason,
        "unresolved_period": unresolved,
        "species_names": names,
        "stationary": {
            "t_min": _number(ts[0]),
            "t_max": _number(ts[-1]),
            "samples": int(ts.size),
            "dt": dt,
            "automatic": automatic,
            "requested_t_min": _number(t_start),
        },
        "mean": per_species(xs.mean(axis=0)),
        "formation": per_species(formed),
        "mixture_formation": formation,
        "asymmetry_amplitude": per_species(asymmetry_amplitude(xs)),
        "oscillation_amplitude": per_species([c.amplitude for c in cycles]),
        "rms_amplitude": per_species(rms_amplitude(xs)),
        "frequency": resolved([s.peak_frequency for s in spectra]),
        "period": resolved([s.peak_period for s in spectra]),
        "quality_factor": per_species([s.quality_factor for s in spectra]),
        "satellite_peaks": {
            name: [
                {
                    "frequency": _number(p.frequency),
                    "power": _number(p.power),
                    "relative_power": _number(p.relative_power),
                }
                for p in spectrum.satellites
            ]
            for name, spectrum in zip(names, spectra, strict=True)
        },
        "period_spread": {
            name: {
                "mean_cycle_period": _number(c.mean_period),
                "std": _number(c.period_std),
                "cv": _number(c.period_cv),
                "cycles": c.count,
            }
            for name, c in zip(names, cycles, strict=True)
        },
    }

    lags: dict[str, Any] = {}
    reference_frequency = spectra[0].peak_frequency if names[0] not in unresolved else math.nan
    for s in range(1, species):
        frequency = reference_frequency
        if not math.isfinite(frequency) and names[s] not in unresolved:
            frequency = spectra[s].peak_frequency
        if not math.isfinite(frequency):
            lags[names[s]] = None
            continue
        lag = phase_lag(ts, xs[:, 0], xs[:, s], frequency)
        lags[names[s]] = {
            "reference": names[0],
            "frequency": _number(lag.frequency),
            "cycles": _number(lag.cycles),
            "time": _number(lag.time),
            "antiphase_cycles": _number(lag.antiphase_cycles),
            "antiphase_time": _number(lag.antiphase_time),
            "coherence": _number(lag.coherence),
        }
    result["phase_lag"] = lags
    result["standard_errors"] = _within_run_errors(ts, xs, names, spectra, cycles, unresolved)
    details = criteria.to_dict()
    result["regime_criteria"] = {
        "thresholds": details["thresholds"],
        "species": dict(zip(names, details["species"], strict=True)),
    }

    if temperature is not None:
        temp = np.asarray(temperature, dtype=np.float64)
        if temp.shape != x_all.shape:
            raise UserInputError(
                f"temperature must have the shape of n_left {x_all.shape}, got {temp.shape}"
            )
        mean_temp = _stationary_mean(temp[keep])
        result["temperature"] = per_species(mean_temp)
        result["temperature_ratio"] = {
            names[s]: _number(mean_temp[s] / mean_temp[0]) if mean_temp[0] > 0 else None
            for s in range(1, species)
        }
    if mean_height is not None:
        height = np.asarray(mean_height, dtype=np.float64)
        if height.shape != (*x_all.shape, 2):
            raise UserInputError(
                f"mean_height must have shape {(*x_all.shape, 2)}, got {height.shape}"
            )
        mean_h = _stationary_mean(height[keep])  # [S, 2]
        result["mean_height"] = {
            names[s]: {side: _number(mean_h[s, b]) for b, side in enumerate(SIDES)}
            for s in range(species)
        }
        result["vertical_segregation"] = {
            names[s]: {side: _number(mean_h[s, b] - mean_h[0, b]) for b, side in enumerate(SIDES)}
            for s in range(1, species)
        }
    return result


def _within_run_errors(ts: np.ndarray, xs: np.ndarray, names: Sequence[str], spectra: Any,
                       cycles: Any, unresolved: Mapping[str, Any]) -> dict[str, Any]:
    """Standard errors from blocks of one run
    ([`granular_clock.analysis.blocks`][granular_clock.analysis.blocks]): of the mean cycle period
    and the oscillation amplitude from blocks of cycles, of the asymmetry amplitude from blocks of
    whole cycles (time blocks without cycles), of the phase lag from blocks of its cycle-by-cycle
    values ([`per_cycle_lags`][granular_clock.analysis.blocks.per_cycle_lags]); ``None`` where there
    are too few blocks. (The cross-spectral lag computed on blocks of the record
    gave half the spread between independent runs: not used.)"""
    from granular_clock.analysis.blocks import block_error, per_cycle_lags, time_block_error

    out: dict[str, Any] = {}
    period0 = spectra[0].peak_period if names[0] not in unresolved else math.nan
    for s, name in enumerate(names):
        c = cycles[s]
        period = spectra[s].peak_period if name not in unresolved else math.nan

        def asymmetry(b: np.ndarray, s: int = s) -> float:
            return float(np.mean(np.abs(xs[b, s] - 0.5)))

        entry: dict[str, Any] = {
            "mean_cycle_period": block_error(c.periods),
            "oscillation_amplitude": block_error(0.5 * np.asarray(c.swings)),
            "asymmetry_amplitude": time_block_error(
                ts, period if math.isfinite(period) else period0, asymmetry, c.crossing_times),
        }
        if s > 0 and cycles[0].count and c.count:
            # the cycle-by-cycle lag behind the reference species (its mean agrees
            # with the cross-spectral lag; its block error is the lag's error)
            entry["phase_lag_cycles"] = block_error(
                per_cycle_lags(cycles[0].crossing_times, c.crossing_times))
        out[name] = {k: _number(v) if v is not None else None for k, v in entry.items()}
    return out

