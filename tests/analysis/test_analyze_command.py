"""granular-clock analyze RUN.h5: summary, JSON, plot, one-line errors."""

import json

import numpy as np
import pytest
from cli_checks import check_plot_refusals

from granular_clock.analysis.synthetic import clock_signal
from granular_clock.cli import main
from granular_clock.config import SimulationConfig


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    io = pytest.importorskip("granular_clock.io")
    config = SimulationConfig()
    t = np.arange(0.0, 40000.0, 5.0)
    n = t.size
    height = np.broadcast_to(np.array([[10.0, 11.0], [30.0, 31.0]]), (n, 2, 2)).copy()
    timeseries = {
        "t": t,
        "n_left": clock_signal(t, period=1000.0, transient=500.0, seed=4),
        "temperature": np.column_stack([np.full(n, 20.0), np.full(n, 13.0)]),
        "mean_height": height,
        "collisions": np.arange(n, dtype=np.int64) * 1000,
    }
    rng = np.random.default_rng(0)
    count = config.n_discs
    final = {
        "x": rng.uniform(10.0, 190.0, count), "y": rng.uniform(10.0, 100.0, count),
        "vx": np.zeros(count), "vy": np.zeros(count),
        "diameter": np.r_[np.ones(500), np.full(100, 8.0)], "mass": np.ones(count),
        "species": np.r_[np.zeros(500), np.ones(100)].astype(np.int32), "t": t[-1],
    }
    path = tmp_path_factory.mktemp("runs") / "clock.h5"
    io.write_run(path, config=config, timeseries=timeseries, final=final, complete=True)
    return path


def test_json_output_has_the_summary_keys(run_file, capsys):
    assert main(["analyze", str(run_file), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    for key in ("regime", "asymmetry_amplitude", "oscillation_amplitude", "period",
                "frequency", "period_spread", "phase_lag", "temperature_ratio",
                "mean_height", "vertical_segregation", "run"):
        assert key in result
    assert result["regime"] == "periodic"
    assert result["species_names"] == ["small", "big"]
    assert result["temperature_ratio"]["big"] == pytest.approx(0.65)


def test_human_summary_and_plot(run_file, tmp_path, capsys):
    figure = tmp_path / "analysis.png"
    assert main(["analyze", str(run_file), "--t-min", "8000", "--plot", str(figure)]) == 0
    out = capsys.readouterr().out
    assert "regime: periodic" in out
    assert "start given" in out
    assert figure.stat().st_size > 0


def test_missing_file_is_exit_2_and_one_line(tmp_path, capsys):
    missing = tmp_path / "nope.h5"
    assert main(["analyze", str(missing)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("granular-clock: error:") and "nope.h5" in lines[0]


def test_t_min_past_the_end_is_exit_2(run_file, capsys):
    assert main(["analyze", str(run_file), "--t-min", "1e9"]) == 2
    assert "t_min" in capsys.readouterr().err



def test_a_plot_that_cannot_be_written_or_exists_is_one_line_before_any_work(
        run_file, tmp_path, capsys):
    check_plot_refusals("analyze", run_file, tmp_path, capsys)
