"""``reproduce`` end to end on the tiny test plan: every file, then a resumed rerun."""

from __future__ import annotations

import json

import pytest

from granular_clock.cli import main
from granular_clock.errors import UserInputError
from granular_clock.reproduce import (
    ANIMATION_FILE,
    FIGURE_FILES,
    PRESETS,
    SUMMARY_FILE,
    SWEEP_CSV,
    reproduce,
    run_state,
)


def test_reproduce_writes_every_figure_and_its_data_then_reuses_the_runs(tmp_path, capsys):
    out = tmp_path / "paper"
    summary = reproduce(out, "tiny", progress=False, log_stream=None)
    plan = PRESETS["tiny"]
    for name in [*FIGURE_FILES, ANIMATION_FILE, SWEEP_CSV, SUMMARY_FILE, "fig2a_spectrum.csv",
                 "fig2b_model.csv", "sweep/sweep.json", "one_component.png",
                 "one_component.csv", "model_from_rates.png", "model_from_rates.csv",
                 "ratio_search.png", "ratio_search.md"]:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    assert summary["missing"] == {}
    assert summary["fig3"]["bifurcation"]["R"] == 3.0
    assert len(list((out / "sweep").glob("*.h5"))) == len(plan.sweep_gammas)
    assert len(list((out / "runs").glob("*.h5"))) == 2
    on_disk = json.loads((out / SUMMARY_FILE).read_text())
    assert on_disk["plan"]["name"] == "tiny"
    assert len(on_disk["sweep_rows"]) == len(plan.sweep_gammas)
    assert on_disk["fig1"]["times"][0] == 0.0
    assert {r["status"] for r in on_disk["runs"]} == {"run"}
    assert len(list((out / "one_component").glob("*.h5"))) == len(plan.one_component_gammas)

    # the command on the same folder runs nothing again
    assert main(["reproduce", "--preset", "tiny", "--out", str(out), "--quiet",
                 "--no-animation"]) == 0
    rerun = json.loads((out / SUMMARY_FILE).read_text())
    assert {r["status"] for r in rerun["runs"]} == {"read"}
    assert {r["status"] for r in rerun["sweep_rows"]} == {"read"}
    assert str(out / "fig1_snapshots.png") in capsys.readouterr().out

    # vector figures from the same runs: --format svg writes the figures as SVG
    assert main(["reproduce", "--preset", "tiny", "--out", str(out), "--quiet",
                 "--no-animation", "--format", "svg"]) == 0
    assert str(out / "fig1_snapshots.svg") in capsys.readouterr().out
    for name in FIGURE_FILES:
        svg = (out / name).with_suffix(".svg")
        assert svg.read_bytes().startswith(b"<?xml"), svg

    # another sweep in the same folder is refused before anything runs
    with pytest.raises(UserInputError, match="another sweep"):
        reproduce(out, "tiny", progress=False, log_stream=None, sweep_gammas=(0.5, 0.9))
    assert not list((out / "sweep").glob("gamma=0.9*"))


def test_a_run_file_of_another_configuration_is_refused(tiny_run_path):
    other = PRESETS["tiny"].clock_config().replace(gamma=0.9)
    with pytest.raises(UserInputError, match="another configuration"):
        run_state(tiny_run_path, other)


def test_quick_and_full_plans_use_the_paper_system_and_gammas():
    quick, full = PRESETS["quick"], PRESETS["full"]
    for plan in (quick, full):
        assert [s.count for s in plan.base.species] == [500, 100]
        assert plan.clock_config().gamma == 0.58 and plan.clock_config().snapshot_interval
        assert plan.spectrum_config().gamma == 0.48
    assert full.spectrum_config().collisions == 500_000_000
    assert min(quick.sweep_gammas) <= 0.3 and max(quick.sweep_gammas) >= 1.2


def test_an_interrupted_run_is_resumed_from_its_checkpoint(tmp_path):
    import os
    import signal

    from granular_clock.io import read_run
    from granular_clock.md.run import RunInterrupted, simulate
    from granular_clock.reproduce import run_single

    config = PRESETS["tiny"].clock_config()
    path = tmp_path / "clock.h5"

    def interrupt(t: float, collisions: int) -> None:
        if t > 0.3 * config.duration:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(RunInterrupted):
        simulate(config, out=path, progress=interrupt)
    assert run_state(path, config) == "checkpoint"
    info = run_single({"label": "clock", "config": config.to_dict(), "path": str(path)})
    assert info["status"] == "resumed"
    assert run_state(path, config) == "complete"
    assert float(read_run(path).final["t"]) == config.duration
