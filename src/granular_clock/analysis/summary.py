"""One call that measures everything: :func:`analyze_signal` -> JSON-able dict."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from granular_clock.analysis.amplitudes import asymmetry_amplitude, rms_amplitude
from granular_clock.analysis.cycles import find_cycles
from granular_clock.analysis.phase import phase_lag
from granular_clock.analysis.regimes import RegimeThresholds, regime_criteria
from granular_clock.analysis.signals import as_signal
from granular_clock.analysis.spectrum import Spectrum
from granular_clock.analysis.stationary import stationary_part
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
        (:func:`~granular_clock.analysis.stationary.transient_end`).
    thresholds : RegimeThresholds, optional
        Of the regime classifier.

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
        ``phase_lag``, ``regime_criteria``; with ``temperature``: ``temperature``,
        ``temperature_ratio``; with ``mean_height``: ``mean_height``
        (``{species: {"L": h, "R": h}}``), ``vertical_segregation`` (height of the
        species above species 0, per box: > 0 means it rides above the small discs).
        See ``docs/analysis.md``.
    """
    t_all, x_all, dt = as_signal(t, n_left)
    species = x_all.shape[1]
    names = _species_names(species_names, species)
    automatic = t_min is None
    ts, xs, t_start = stationary_part(t_all, x_all, t_min=t_min)
    keep = slice(t_all.size - ts.size, None)

    criteria = regime_criteria(ts, xs, thresholds=thresholds, stationary=True)
    spectra = [Spectrum().compute(ts, xs[:, s]) for s in range(species)]
    cycles = [
        find_cycles(ts, xs[:, s], period=spectra[s].peak_period) for s in range(species)
    ]

    def per_species(values: Sequence[Any]) -> dict[str, Any]:
        return {name: _number(v) for name, v in zip(names, values, strict=True)}

    result: dict[str, Any] = {
        "regime": criteria.regime,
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
        "asymmetry_amplitude": per_species(asymmetry_amplitude(xs)),
        "oscillation_amplitude": per_species([c.amplitude for c in cycles]),
        "rms_amplitude": per_species(rms_amplitude(xs)),
        "frequency": per_species([s.peak_frequency for s in spectra]),
        "period": per_species([s.peak_period for s in spectra]),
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
    reference_frequency = spectra[0].peak_frequency
    for s in range(1, species):
        frequency = reference_frequency
        if not math.isfinite(frequency):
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
