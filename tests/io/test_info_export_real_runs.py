"""``info`` and ``export`` of real run files in the states a run leaves them:
killed before its first checkpoint (nothing committed), changed while running
(the live view's gamma/alpha changes, recorded in ``/changes``).  ``--json``
output is always strict JSON: no ``NaN`` or ``Infinity`` token, ``null``
instead."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from granular_clock.cli import main
from granular_clock.io import read_run

KILLED_EARLY = """
import os, sys
from granular_clock.config import SimulationConfig, Species
from granular_clock.md.operations import Action
from granular_clock.md.run import Run
from granular_clock.md.triggers import Periodic

config = SimulationConfig(species=(Species("small", 40, 1.0), Species("big", 8, 3.0)),
                          W=30.0, H=30.0, gamma=0.5, duration=10.0, sample_interval=1.0,
                          snapshot_interval=2.0, seed=7, checkpoint_interval=3600.0)
run = Run(config, out=sys.argv[1], handle_signals=False)
run.add(Action(lambda run: os._exit(9), Periodic(3.0, phase=3.0)))  # before any checkpoint
run.run()
"""

CHANGED = """
import sys
from granular_clock.config import SimulationConfig, Species
from granular_clock.md import layout
from granular_clock.md.operations import Action
from granular_clock.md.run import Run
from granular_clock.md.triggers import Periodic

config = SimulationConfig(species=(Species("small", 40, 1.0), Species("big", 8, 3.0)),
                          W=30.0, H=30.0, gamma=0.5, duration=6.0, sample_interval=1.0,
                          seed=7)
run = Run(config, out=sys.argv[1], handle_signals=False)
changes = iter([("gamma", 0.25), ("alpha", 0.9)])

def change(run):  # what the live view's worker does on a gamma or alpha command
    cmd, value = next(changes, (None, None))
    if cmd is None:
        return
    new = run.config.replace(**{cmd: value})
    if cmd == "gamma":
        run.sim.fp[layout.P_TG] = new.T_G
    else:
        run.sim.fp[layout.P_ALPHA] = new.alpha
    run.config = new
    run.record_change({"set": cmd, "value": value, "by": "live view"})

run.add(Action(change, Periodic(2.0, phase=2.0)))
run.run()
"""


def _run(script: str, path, status: int) -> None:
    done = subprocess.run([sys.executable, "-c", script, str(path)], env={**os.environ},
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == status, done.stderr


@pytest.fixture(scope="module")
def killed_early(tmp_path_factory):
    path = tmp_path_factory.mktemp("early") / "early.h5"
    _run(KILLED_EARLY, path, 9)
    return path


@pytest.fixture(scope="module")
def changed(tmp_path_factory):
    path = tmp_path_factory.mktemp("changed") / "changed.h5"
    _run(CHANGED, path, 0)
    return path


def _strict_json(text: str):
    def refuse(token):
        raise AssertionError(f"not JSON: {token}")
    return json.loads(text, parse_constant=refuse)


def test_export_of_a_run_killed_before_its_first_checkpoint_is_refused(killed_early, tmp_path,
                                                                       capsys):
    run = read_run(killed_early)
    assert run.n_samples == 0 and run.snapshots is None and not run.complete
    for fmt in ("xyz", "gsd"):
        for extra in ([], ["--json"]):
            out = tmp_path / f"out.{fmt}"
            status = main(["export", str(killed_early), "--format", fmt, "--out", str(out),
                           *extra])
            captured = capsys.readouterr()
            assert status == 2, captured.out
            assert captured.out == ""
            assert captured.err.count("\n") == 1 and "nothing to export" in captured.err
            assert str(killed_early) in captured.err
            assert not out.exists()


def test_info_json_of_a_run_killed_before_its_first_checkpoint_is_strict_json(killed_early,
                                                                              capsys):
    assert main(["info", str(killed_early), "--json"]) == 0
    summary = _strict_json(capsys.readouterr().out)
    assert summary["n_samples"] == 0 and summary["complete"] is False
    assert summary["final_time"] is None and summary["t_first"] is None
    assert main(["info", str(killed_early)]) == 0
    assert "simulated time  -" in capsys.readouterr().out


def test_export_json_of_a_run_is_strict_json(changed, tmp_path, capsys):
    out = tmp_path / "changed.xyz"
    assert main(["export", str(changed), "--out", str(out), "--json"]) == 0
    summary = _strict_json(capsys.readouterr().out)
    assert summary["frames"] == 1 and summary["from_snapshots"] is False
    assert summary["t_first"] == summary["t_last"] == 6.0


def test_info_prints_the_changes_made_while_the_run_went_on(changed, capsys):
    history = read_run(changed).attrs["history"]
    assert [h["action"] for h in history] == ["start", "change", "change"]
    assert main(["info", str(changed)]) == 0
    out = capsys.readouterr().out
    assert "?" not in out, out
    lines = [line for line in out.splitlines() if ": change " in line]
    assert len(lines) == 2, out
    for line, (name, value, entry) in zip(lines, [("gamma", "0.25", history[1]),
                                                  ("alpha", "0.9", history[2])], strict=True):
        assert f"change {name} = {value}" in line, line
        assert f"t = {entry['t']:.10g}" in line and f"{entry['collisions']} collisions" in line
        assert "by live view" in line, line
    assert main(["info", str(changed), "--json"]) == 0
    summary = _strict_json(capsys.readouterr().out)
    assert summary["history"][1]["set"] == "gamma" and summary["history"][1]["value"] == 0.25
