"""The figures printed after a run: the rate leaves the compilation out, and
``simulate --json`` prints the run's summary."""

from __future__ import annotations

import json
import math

from granular_clock.cli import main
from granular_clock.io import read_run
from granular_clock.md import commands


def test_rate_meter_leaves_out_the_first_call(monkeypatch):
    """Fake clock: the first call into the loop ends at 5 s (compilation), then
    1,000,000 collisions a second.  The rate is 1e6, not the 0.x e6 the whole
    wall time would give."""
    clock = iter([0.0, 5.0, 6.0, 7.0, 8.0])
    monkeypatch.setattr(commands.time, "perf_counter", lambda: next(clock))
    seen = []
    meter = commands.RateMeter(lambda t, c: seen.append((t, c)))
    for k, collisions in enumerate([100_000, 1_100_000, 2_100_000, 3_100_000]):
        meter(float(k), collisions)
    assert meter.first_call_seconds == 5.0
    assert meter.rate == 1_000_000.0
    assert seen == [(0.0, 100_000), (1.0, 1_100_000), (2.0, 2_100_000), (3.0, 3_100_000)]


def test_rate_meter_of_a_run_within_one_call_is_nan():
    meter = commands.RateMeter()
    assert math.isnan(meter.rate)
    meter(1.0, 10)
    assert math.isnan(meter.rate)


def test_simulate_json_prints_the_summary(tmp_path, capsys):
    out = tmp_path / "run.h5"
    assert main(["simulate", "--n-small", "40", "--n-big", "8", "--W", "30", "--H", "30",
                 "--size-ratio", "3", "--duration", "30", "--sample-interval", "1",
                 "--seed", "2", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    run = read_run(out)
    assert summary["path"] == str(out)
    assert summary["t"] == 30.0 == float(run.final["t"])
    assert summary["collisions"] == run.attrs["final_collisions"] > 0
    assert summary["samples"] == 31 == run.n_samples
    assert summary["stopped_by"] == "duration"
    assert summary["continued_from"] is None and summary["forked"] is False
    rate = summary["collisions_per_second"]
    assert rate is None or rate > 0
    assert summary["first_call_seconds"] > 0
