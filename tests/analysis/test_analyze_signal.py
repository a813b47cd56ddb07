"""analyze_signal: one JSON-able dict with every quantity."""

import json

import numpy as np
import pytest

from granular_clock.analysis.summary import analyze_signal
from granular_clock.analysis.synthetic import asymmetric_signal, clock_signal
from granular_clock.errors import UserInputError

T = np.arange(0.0, 40000.0, 5.0)
KEYS = {
    "regime", "species_names", "stationary", "mean", "asymmetry_amplitude",
    "oscillation_amplitude", "rms_amplitude", "frequency", "period", "quality_factor",
    "satellite_peaks", "period_spread", "phase_lag", "regime_criteria",
}


def test_clock_summary_holds_every_quantity_and_is_json():
    x = clock_signal(T, period=1000.0, lag_cycles=0.1, transient=500.0, seed=0)
    result = analyze_signal(T, x)
    assert KEYS <= set(result)
    json.dumps(result, allow_nan=False)  # no NaN, only plain types
    assert result["regime"] == "periodic"
    assert result["species_names"] == ["small", "big"]
    assert result["period"]["small"] == pytest.approx(1000.0, rel=0.15)
    assert result["period_spread"]["big"]["cv"] == pytest.approx(0.2, abs=0.08)
    assert result["phase_lag"]["big"]["antiphase_cycles"] == pytest.approx(0.1, abs=0.01)
    assert result["stationary"]["automatic"] is True
    assert result["stationary"]["t_min"] >= 4000.0


def test_temperature_ratio_and_vertical_segregation():
    x = clock_signal(T, period=1000.0, seed=1)
    n = T.size
    temperature = np.column_stack([np.full(n, 20.0), np.full(n, 12.0)])
    height = np.empty((n, 2, 2))
    height[:, 0] = [10.0, 11.0]  # small discs, boxes L and R
    height[:, 1] = [30.0, 25.0]  # big discs ride above
    height[: n // 20, 1, 1] = np.nan  # an empty box during the transient
    result = analyze_signal(
        T, x, temperature=temperature, mean_height=height, species_names=["s", "b"]
    )
    json.dumps(result, allow_nan=False)
    assert result["temperature_ratio"] == {"b": pytest.approx(0.6)}
    assert result["mean_height"]["b"] == {"L": 30.0, "R": 25.0}
    assert result["vertical_segregation"]["b"] == {"L": 20.0, "R": 14.0}


def test_asymmetric_summary_and_given_t_min():
    x = asymmetric_signal(T, levels=(0.35, 0.9), seed=2)
    result = analyze_signal(T, x, t_min=20000.0)
    assert result["regime"] == "asymmetric"
    assert result["stationary"] == {
        "t_min": 20000.0, "t_max": T[-1], "samples": 4000, "dt": 5.0,
        "automatic": False, "requested_t_min": 20000.0,
    }
    assert result["asymmetry_amplitude"]["big"] == pytest.approx(0.4, abs=0.005)
    json.dumps(result, allow_nan=False)


def test_shapes_are_checked():
    x = clock_signal(T, period=1000.0, seed=3)
    with pytest.raises(UserInputError, match="temperature must have the shape"):
        analyze_signal(T, x, temperature=np.ones((T.size, 3)))
    with pytest.raises(UserInputError, match="mean_height must have shape"):
        analyze_signal(T, x, mean_height=np.ones((T.size, 2)))
    with pytest.raises(UserInputError, match="species_names"):
        analyze_signal(T, x, species_names=["only one"])
    with pytest.raises(UserInputError, match="rows"):
        analyze_signal(T[:-1], x)
