"""Issue 17, item 4: replicas give standard errors, error bars and the onset of the
oscillation with a confidence interval."""

import json
import math

import numpy as np
import pytest

from granular_clock.analysis.replicas import oscillation_onset, summarize


def _rows(values, amplitude, replicas, noise, seed=0, onset=0.8):
    """Sweep rows of a supercritical onset: A^2 = 2 (onset - gamma), periodic below
    the onset, homogeneous above, with Gaussian noise on A."""
    rng = np.random.default_rng(seed)
    rows = []
    for g in values:
        for r in range(replicas):
            a2 = amplitude * max(onset - g, 0.0)
            a = math.sqrt(a2) + noise * rng.standard_normal()
            rows.append({"gamma": g, "seed": r, "file": "x", "status": "run",
                         "regime": "periodic" if g < onset else "homogeneous",
                         "oscillation_small": abs(a), "period": 100.0 + r, "reason": None})
    return rows


def test_summary_means_standard_errors_and_majority_regime():
    rows = _rows([0.5, 0.6, 0.9], 2.0, 4, 0.01)
    rows[0]["regime"] = "intermittent"  # one replica of four disagrees
    rows[1]["period"] = None            # one replica without a period
    out = summarize(rows, "gamma")
    assert [r["gamma"] for r in out] == [0.5, 0.6, 0.9]
    first = out[0]
    assert first["replicas"] == 4 and first["regime"] == "periodic"
    assert first["regime_agreement"] == 0.75
    periods = [100.0, 102.0, 103.0]  # replica 1 has no period
    assert first["period_n"] == 3
    assert first["period"] == pytest.approx(np.mean(periods))
    assert first["period_se"] == pytest.approx(np.std(periods, ddof=1) / math.sqrt(3))
    amps = [r["oscillation_small"] for r in rows if r["gamma"] == 0.6]
    assert out[1]["oscillation_small_se"] == pytest.approx(np.std(amps, ddof=1) / 2.0)
    single = summarize(rows[:1], "gamma")[0]
    assert single["period_se"] is None and single["replicas"] == 1


def test_onset_recovers_a_known_hopf_point_within_its_interval():
    """A^2 = 2 (0.8 - gamma) with noise 0.01 on A: the root of the fitted line is
    0.8 to within the bootstrap interval, which is narrow (noise on A^2 about
    2 A 0.01 = 0.02, over a slope of 2: a few 1e-3 in gamma)."""
    rows = _rows([0.5, 0.6, 0.7, 0.9, 1.0], 2.0, 5, 0.01, seed=3)
    onset = oscillation_onset(rows, "gamma", "small")
    low, high = onset["ci95"]
    assert low < 0.8 < high
    assert high - low < 0.05
    assert onset["estimate"] == pytest.approx(0.8, abs=0.02)
    assert onset["values"] == [0.5, 0.6, 0.7]
    # a mutated law (A, not A^2, linear in gamma) gives another, wrong root: the
    # estimator uses the square
    wrong = _rows([0.5, 0.6, 0.7, 0.9, 1.0], 2.0, 5, 0.0)
    for r in wrong:
        if r["regime"] == "periodic":
            r["oscillation_small"] = math.sqrt(2.0 * (0.8 - r["gamma"]) ** 2 + 0.3)
    assert abs(oscillation_onset(wrong, "gamma", "small")["estimate"] - 0.8) > 0.05


def test_onset_says_why_it_cannot_tell():
    rows = _rows([0.5, 0.9], 2.0, 3, 0.01)
    assert "a line needs two" in oscillation_onset(rows, "gamma", "small")["reason"]
    rows = _rows([0.5, 0.6, 0.7], 2.0, 3, 0.01)
    assert "outside the sweep" in oscillation_onset(rows, "gamma", "small")["reason"]


def test_sweep_seeds_runs_replicas_and_draws_error_bars(tmp_path, capsys):
    from granular_clock.cli import main

    out = tmp_path / "sweep"
    status = main(["sweep", "--values", "0.5,0.8", "--seeds", "2", "--duration", "300",
                   "--n-small", "60", "--n-big", "12", "--size-ratio", "4", "--W", "40",
                   "--H", "40", "--sample-interval", "1", "--workers", "2", "--out", str(out),
                   "--json", "--quiet"])
    assert status == 0, capsys.readouterr().err
    data = json.loads(capsys.readouterr().out)
    assert [r["gamma"] for r in data["rows"]] == [0.5, 0.5, 0.8, 0.8]
    assert len({r["seed"] for r in data["rows"]}) == 4
    assert [s["replicas"] for s in data["summary"]] == [2, 2]
    assert "mean_small_se" in data["summary"][0] and "onset" in data
    assert (out / "sweep_summary.csv").exists() and (out / "bifurcation.png").exists()
    status = main(["sweep", "--values", "0.5", "--seeds", "0", "--out", str(out), "--quiet"])
    assert status == 2
    assert "--seeds must be a positive integer" in capsys.readouterr().err


def test_summarize_counts_only_finite_numbers_and_keeps_the_first_rows_columns():
    """Missing values of every kind (None, a string, a bool, inf, NaN, an absent
    key) are left out of the mean, the standard error and the count; a value
    whose first row lacks a column has no such column."""
    rows = [
        {"gamma": 0.5, "seed": 0, "regime": "periodic", "period": 10.0, "extra": 1.0},
        {"gamma": 0.5, "seed": 1, "regime": "periodic", "period": None, "extra": True},
        {"gamma": 0.5, "seed": 2, "regime": "homogeneous", "period": 14.0, "extra": "x"},
        {"gamma": 0.5, "seed": 3, "regime": "periodic", "period": math.inf},
        {"gamma": 0.7, "seed": 0, "regime": "homogeneous", "period": math.nan},
        {"gamma": 0.7, "seed": 1, "regime": "homogeneous", "period": 3.0, "extra": 5.0},
    ]
    first, second = summarize(rows, "gamma")
    assert first["gamma"] == 0.5 and first["replicas"] == 4
    assert first["regime"] == "periodic" and first["regime_agreement"] == 0.75
    assert first["period_n"] == 2 and first["period"] == 12.0
    assert first["period_se"] == pytest.approx(np.std([10.0, 14.0], ddof=1) / math.sqrt(2))
    assert first["extra_n"] == 1 and first["extra"] == 1.0 and first["extra_se"] is None
    assert second["period_n"] == 1 and second["period"] == 3.0 and second["period_se"] is None
    assert "extra" not in second  # its first row has no such column
    assert list(first)[:4] == ["gamma", "replicas", "regime", "regime_agreement"]
    assert summarize([], "gamma") == []


def _freezing_rows(values, replicas, gamma_ss, width, seed=0):
    """Replicas that freeze (asymmetric) with probability ``1 / (1 + exp((g -
    gamma_ss) / width))``, else tick: the known transition point is ``gamma_ss``."""
    rng = np.random.default_rng(seed)
    rows = []
    for g in values:
        p = 1.0 / (1.0 + math.exp((g - gamma_ss) / width))
        for r in range(replicas):
            rows.append({"gamma": g, "seed": r,
                         "regime": "asymmetric" if rng.uniform() < p else "periodic"})
    return rows


def test_freezing_point_covers_the_known_transition_at_its_level():
    """Over 60 synthetic sweeps with a known gamma** = 0.37, the 95 % interval holds
    it in at least 85 % of them (binomial: 57 +- 1.7 of 60 expected; the
    interpolation's bias between grid values is small here)."""
    from granular_clock.analysis.replicas import freezing_point

    values = [0.30, 0.33, 0.36, 0.39, 0.42, 0.45]
    hits = 0
    for k in range(60):
        out = freezing_point(_freezing_rows(values, 8, 0.37, 0.015, seed=k), "gamma",
                             resamples=400, seed=k)
        assert out["estimate"] is not None
        lo, hi = out["ci95"]
        hits += int(lo <= 0.37 <= hi)
    assert hits >= 51, hits
    one = freezing_point(_freezing_rows(values, 8, 0.37, 0.015), "gamma")
    assert one["estimate"] == pytest.approx(0.37, abs=0.02)
    assert one["fractions"][0.30]["replicas"] == 8


def test_freezing_point_says_why_it_cannot_tell():
    from granular_clock.analysis.replicas import freezing_point

    moving = [{"gamma": g, "regime": "periodic"} for g in (0.5, 0.6)]
    assert "no value with half" in freezing_point(moving, "gamma")["reason"]
    frozen = [{"gamma": g, "regime": "asymmetric"} for g in (0.3, 0.4)]
    assert "outside the sweep" in freezing_point(frozen, "gamma")["reason"]


def test_within_run_errors_predict_the_spread_between_independent_runs():
    """Block errors of one run are honest: over 24 independent synthetic clocks
    (period 200 wandering by 20 % a cycle, 40 cycles each), the mean of the
    within-run standard errors matches the standard deviation of the run values
    within the scatter of 24 runs (a standard deviation from 24 values is known to
    about 15 %; a factor 0.6-1.6 allowed).  The phase lag's error is that of its
    cycle-by-cycle values, set against the spread of the cross-spectral lag that
    ``analyze`` reports.  (Shown to matter: the cross-spectral lag on blocks of the
    record gave half the spread; blocks cut anywhere, not at whole cycles, gave the
    asymmetry amplitude three times its spread.)"""
    from granular_clock.analysis.summary import analyze_signal
    from granular_clock.analysis.synthetic import clock_signal

    t = np.arange(0.0, 8000.0, 2.0)
    values: dict[str, list[float]] = {"mean_cycle_period": [], "oscillation_amplitude": [],
                                      "asymmetry_amplitude": [], "phase_lag_cycles": []}
    errors: dict[str, list[float]] = {k: [] for k in values}
    for k in range(24):
        out = analyze_signal(t, clock_signal(t, period=200.0, seed=100 + k), t_min=0.0)
        se = out["standard_errors"]
        values["mean_cycle_period"].append(out["period_spread"]["small"]["mean_cycle_period"])
        values["oscillation_amplitude"].append(out["oscillation_amplitude"]["small"])
        values["asymmetry_amplitude"].append(out["asymmetry_amplitude"]["small"])
        values["phase_lag_cycles"].append(out["phase_lag"]["big"]["cycles"])
        for key in ("mean_cycle_period", "oscillation_amplitude", "asymmetry_amplitude"):
            errors[key].append(se["small"][key])
        errors["phase_lag_cycles"].append(se["big"]["phase_lag_cycles"])
    for key in values:
        spread = float(np.std(values[key], ddof=1))
        predicted = float(np.mean(errors[key]))
        assert 0.6 < predicted / spread < 1.6, (key, predicted, spread)


def test_onset_with_a_noise_floor_lands_on_the_boundary():
    """A measured amplitude never falls to 0 on a finite system: with ``A^2 = 2
    (0.8 - g) + 0.12^2`` (a floor like the default system's), the fit without the
    floor puts gamma* far into the homogeneous range, the fit minus the floor
    measured on the homogeneous side recovers 0.8."""
    rng = np.random.default_rng(3)
    rows = []
    for g in (0.6, 0.65, 0.7, 0.75, 0.85, 0.9):
        for r in range(6):
            a2 = 2.0 * max(0.8 - g, 0.0) * 0.05 + 0.12 ** 2
            rows.append({"gamma": g, "seed": r,
                         "regime": "periodic" if g < 0.8 else "homogeneous",
                         "oscillation_small": math.sqrt(a2) * (1 + 0.02 * rng.standard_normal())})
    raw = oscillation_onset(rows, "gamma", "small", subtract_floor=False, resamples=300)
    fixed = oscillation_onset(rows, "gamma", "small", resamples=300)
    assert raw["estimate"] > 0.95
    assert fixed["estimate"] == pytest.approx(0.8, abs=0.02)
    lo, hi = fixed["ci95"]
    assert lo <= 0.8 <= hi
