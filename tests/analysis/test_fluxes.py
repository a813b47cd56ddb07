"""Escape rates from crossing records, and the model fitted to them.

- the binned estimator recovers the rate that generated synthetic crossings (two
  compartments whose discs escape at ``k0 F(n, m)``) within its own error bars:
  every bin's z-score, and the chi-square of all bins against its distribution;
- the fit recovers ``A``, ``R``, ``k0``, ``beta`` and ``lam`` from crossings and
  samples that the model itself generated (finite-N noise, plus a measurement
  error on the segregation index), within its bootstrap error bars;
- on a real run: the command prints the fit and the table, draws the surfaces,
  and refuses files without a record and empty ranges with one line, exit 2.

Shown to fail: with the exposure counted per compartment instead of per disc
(``w = data.dt`` in ``escape_rates``) the rates are off by the number of discs
and the binned test fails; with the escape's state taken after the crossing
(``escape_interval = crossing_points`` in ``timeline``) the fitted ``k0`` moves
by 5 of its error bars and the fit test fails (both checked by hand).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from granular_clock.analysis.fluxes import (
    escape_rates,
    fit_model,
    join,
    segregation_index,
    timeline,
)
from granular_clock.analysis.regimes import REGIMES, TOO_SHORT
from granular_clock.analysis.synthetic import model_crossings
from granular_clock.cli import main

TRUE = {"A": 1.6, "R": 3.0, "k0": 0.05, "lam": 0.1}


def _data(d, **kw):
    return timeline(d["t"], d["occupancy"], d["compartment_height"], d["crossings"],
                    d["totals"], **kw)


def test_segregation_index_is_odd_bounded_and_zero_for_equal_heights():
    h = np.array([[[2.0, 3.0], [2.0, 9.0]]])  # [1, S, K]: small 2, 3; big 2, 9
    sigma = segregation_index(h)
    np.testing.assert_allclose(sigma, [[0.0, 0.5]])
    np.testing.assert_allclose(segregation_index(h[:, ::-1, :]), -sigma)


def test_binned_rates_recover_the_generating_rate_within_their_error_bars():
    d = model_crossings(TRUE["A"], TRUE["R"], TRUE["k0"], None, counts=(100, 20),
                        t_end=15_000.0, sample_interval=5.0, seed=3)
    data = _data(d)
    table = escape_rates(data, bins=6)
    assert data.escapes > 10_000
    # the true rate averaged over the states visited in each bin, weighted by
    # exposure: what the estimator estimates
    fractions = data.counts / data.totals[None, :, None]
    true_rate = TRUE["k0"] * np.exp(-(fractions[:, 0] ** 2 + TRUE["R"] * fractions[:, 1] ** 2)
                                    / TRUE["A"])  # [I, K]
    z = []
    for s in range(2):
        weights = data.counts[:, s, :] * data.dt[:, None]
        bn = np.clip(np.searchsorted(table.n_edges, fractions[:, 0], side="right") - 1, 0, 5)
        bm = np.clip(np.searchsorted(table.m_edges, fractions[:, 1], side="right") - 1, 0, 5)
        num = np.zeros((6, 6))
        den = np.zeros((6, 6))
        np.add.at(num, (bn, bm), weights * true_rate)
        np.add.at(den, (bn, bm), weights)
        expected = np.where(den > 0, num / np.where(den > 0, den, 1), np.nan)
        good = table.escapes[s, :, :, 0] >= 25
        z.extend(((table.rate[s, :, :, 0] - expected) / table.error[s, :, :, 0])[good])
    z = np.array(z)
    assert z.size >= 15
    # Poisson counts of >= 25: z is close to standard normal; 4 sigma has a
    # probability 6e-5 a bin, and chi2 of `dof` bins lies within 4 sqrt(2 dof) of dof
    assert np.max(np.abs(z)) < 4.0, z
    dof = z.size
    assert abs(float(np.sum(z ** 2)) - dof) < 4.0 * math.sqrt(2 * dof), (np.sum(z ** 2), dof)


def test_the_fit_recovers_the_parameters_the_model_generated_the_data_with():
    d = model_crossings(TRUE["A"], TRUE["R"], TRUE["k0"], TRUE["lam"], counts=(100, 20),
                        t_end=12_000.0, sample_interval=2.0, sigma_noise=0.02, seed=5)
    data = _data(d, blocks=12)
    fit = fit_model(data, bootstrap=24, seed=1)
    truth = {**TRUE, "beta": 1.0}
    for key in ("A", "R", "k0", "beta", "lam"):
        value, error = getattr(fit, key), fit.errors[key]
        assert math.isfinite(error) and error > 0, key
        # 4 bootstrap standard errors (24 resamples: the error itself is known to ~15 %)
        assert abs(value - truth[key]) < 4.0 * error, (key, value, error)
        # and the measurement means something: relative errors of a few per cent
        # (lam: its regression also fits an offset and a slope, from 12 blocks)
        assert error < (0.2 if key == "lam" else 0.1) * abs(truth[key]), (key, error)
    # the segregation index is the model's s / beta: offset 0, slope 1 / beta
    rel = fit.relaxation
    assert abs(rel["offset"]) < 0.02 and abs(rel["slope"] * fit.beta - 1.0) < 0.1, rel
    assert rel["r2"] > 0.5


def test_the_fit_without_segregation_differs_from_the_truth_when_there_is_one():
    """The segregation term matters: fitting F alone to data with s > 0 gives a
    worse likelihood ratio and a biased R (a check that the term is not inert)."""
    d = model_crossings(TRUE["A"], TRUE["R"], TRUE["k0"], TRUE["lam"], counts=(100, 20),
                        t_end=8_000.0, sample_interval=2.0, seed=6)
    data = _data(d, blocks=8)
    with_s = fit_model(data, bootstrap=10, seed=1)
    without = fit_model(data, segregation=False, bootstrap=10, seed=1)
    assert abs(without.R - TRUE["R"]) > 4.0 * without.errors["R"]
    assert abs(with_s.R - TRUE["R"]) < 4.0 * with_s.errors["R"]


def test_runs_pool_into_one_measurement():
    a = _data(model_crossings(1.6, 3.0, 0.05, None, t_end=3000.0, seed=1), run=0)
    b = _data(model_crossings(1.6, 3.0, 0.05, None, t_end=3000.0, seed=2), run=1)
    both = join([a, b])
    assert both.escapes == a.escapes + b.escapes
    assert both.duration == pytest.approx(a.duration + b.duration)
    rates = escape_rates(both, bins=4)
    assert int(rates.escapes.sum()) == both.escapes


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    from granular_clock.config import SimulationConfig, Species
    from granular_clock.md.run import simulate

    path = tmp_path_factory.mktemp("fluxes") / "run.h5"
    config = SimulationConfig(
        species=(Species("small", 150, 1.0), Species("big", 20, 4.0)), W=60.0, H=50.0,
        gamma=0.5, initial="random", duration=150.0, sample_interval=0.5, seed=7)
    simulate(config, out=path, handle_signals=False)
    return path


def test_fluxes_of_a_real_run(run_file, tmp_path, capsys):
    plot = tmp_path / "rates.png"
    assert main(["fluxes", str(run_file), "--bootstrap", "5", "--bins", "4", "--json",
                 "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["escapes"] > 50
    assert out["fit"]["A"] > 0 and out["fit"]["k0"] > 0
    assert sum(map(sum, np.asarray(out["rates"]["escapes"]).reshape(-1, 1))) == out["escapes"]
    assert plot.stat().st_size > 10_000
    assert main(["fluxes", str(run_file), "--bootstrap", "0", "--no-segregation"]) == 0
    text = capsys.readouterr().out
    assert "A " in text and "escape rate per disc" in text


@pytest.mark.parametrize("flags, message", [
    (["--t-min", "1e9"], "is not before the end"),
    (["--bins", "0"], "--bins must be >= 1"),
    (["--bootstrap", "-1"], "--bootstrap must be >= 0"),
    (["--compare", "--realisations", "0"], "--realisations must be >= 1"),
])
def test_bad_input_gets_one_line_and_status_2(run_file, capsys, flags, message):
    assert main(["fluxes", str(run_file), *flags]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_a_file_without_a_crossing_record_is_refused(tmp_path, capsys):
    import gzip
    import shutil
    from pathlib import Path

    old = Path(__file__).parents[1] / "io" / "data" / "old_format2.h5.gz"
    path = tmp_path / "old.h5"
    with gzip.open(old, "rb") as src, open(path, "wb") as dst:
        shutil.copyfileobj(src, dst)
    assert main(["fluxes", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no crossing record" in err[0]


def test_the_symmetric_threshold_is_the_models_hopf_point():
    """At R = 3, lam = 0.1 the symmetric state loses stability at the Hopf point
    A_H = 1.878607 (docs/model.md, from continuation)."""
    from granular_clock.analysis.bridge import symmetric_threshold

    assert symmetric_threshold(3.0, 0.1) == pytest.approx(1.878607, abs=2e-6)


def test_the_prediction_is_the_models_cycle_in_simulation_time():
    from granular_clock.analysis.bridge import model_prediction
    from granular_clock.analysis.fluxes import ModelFit
    from granular_clock.model.cycles import measure_cycle
    from granular_clock.model.equations import ModelParams

    fit = ModelFit(A=1.75, R=3.0, k0=0.02, beta=1.0, lam_sim=0.002, lam=0.1, errors={},
                   escapes=0, duration=0.0, segregation=True, bootstrap=0)
    out = model_prediction(fit)
    cycle = measure_cycle(ModelParams(A=1.75, R=3.0, lam=0.1), t_transient=3000.0,
                          t_max=40000.0)
    assert out["regime"] == "periodic" and cycle.periodic
    assert out["period"] == pytest.approx(cycle.period / 0.02, rel=1e-9)
    assert out["phase_lag_cycles"] == pytest.approx(cycle.phase_lag / (2 * math.pi))
    high = model_prediction(ModelFit(A=3.0, R=3.0, k0=0.02, beta=1.0, lam_sim=0.002,
                                     lam=0.1, errors={}, escapes=0, duration=0.0,
                                     segregation=True, bootstrap=0))
    assert high["regime"] == "homogeneous" and high["A_threshold"] < 3.0


def test_compare_writes_the_table_and_figure(run_file, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["fluxes", str(run_file), "--compare", "--bootstrap", "3", "--out",
                 str(out)]) == 0
    text = capsys.readouterr().out
    assert "regime sim" in text and "regime model" in text
    rows = json.loads((out / "model_from_rates.json").read_text())
    assert rows[0]["model"]["regime"] in (*REGIMES, TOO_SHORT)
    assert rows[0]["fit"]["A"] > 0
    assert (out / "model_from_rates.csv").read_text().count("\n") == 2
    assert (out / "model_from_rates.png").stat().st_size > 10_000
    assert (out / "model_spectra.png").stat().st_size > 10_000


def test_compare_json_keeps_its_layout_and_adds_the_candidates(run_file, capsys):
    """``{"runs": [...]}``; each run's ``simulation`` and ``model`` (the recommended
    candidate, ``kind`` its name) with ``regime`` and ``period``; ``models`` the
    other candidates, each with its held-out likelihood; the recommendation is the
    law the held-out likelihood selects."""
    from granular_clock.analysis.bridge import MARKOV_CANDIDATES

    assert main(["fluxes", str(run_file), "--compare", "--bootstrap", "2",
                 "--realisations", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["runs"]
    for part in ("simulation", "model"):
        assert {"regime", "period"} <= set(row[part])
    kinds = {*MARKOV_CANDIDATES, "ode-paper"}
    assert row["model"]["kind"] == f"markov-{row['selection']['chosen']}"
    assert set(row["models"]) == kinds - {row["model"]["kind"]}
    for entry in (row["model"], *row["models"].values()):
        assert entry["regime"] in (*REGIMES, TOO_SHORT)
        assert isinstance(entry["heldout_loglik"], float)
    assert row["model"]["realisations"] == 2
    assert sum(row["model"]["regimes"].values()) == 2
    assert "peak_band_95" in row["simulation"]["spectrum"]


def test_compare_with_one_block_is_refused_in_one_line(run_file, capsys):
    assert main(["fluxes", str(run_file), "--compare", "--blocks", "1",
                 "--bootstrap", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "at least 2 time blocks" in err[0]


def test_fluxes_plot_that_cannot_be_written_or_exists_is_one_line(run_file, tmp_path, capsys):
    from cli_checks import check_plot_refusals

    check_plot_refusals("fluxes", run_file, tmp_path, capsys)
