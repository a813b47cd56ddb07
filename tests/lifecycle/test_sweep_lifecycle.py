"""Sweeps in batch use (issue 11, case 7): a stop by SIGTERM within seconds that
saves the points in progress and leaves no process behind, an unreachable
scheduler that changes nothing, a too-short sweep that says so, file names
without folders in them."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import granular_clock.analysis.sweep as sweep_module
from granular_clock.analysis.regimes import TOO_SHORT
from granular_clock.analysis.sweep import MANIFEST, point_filename, run_sweep
from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError
from granular_clock.io import read_run

TINY = ["--n-small", "60", "--n-big", "12", "--size-ratio", "4", "--W", "40", "--H", "40",
        "--sample-interval", "0.5"]


def tiny_base(**changes) -> SimulationConfig:
    return SimulationConfig(
        species=(Species("small", 60, 1.0), Species("big", 12, 4.0)),
        W=40.0, H=40.0, duration=40.0, sample_interval=0.5,
    ).replace(**changes)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out += [int(p) for p in text]
    return out


def test_sigterm_stops_a_sweep_saves_its_points_and_leaves_no_process(tmp_path):
    """The parent gets SIGTERM while both points run: it exits 143 within
    seconds, each point's file holds a checkpoint, no worker outlives it, and
    the same command afterwards resumes both points to their end."""
    out = tmp_path / "sweep"
    argv = [sys.executable, "-m", "granular_clock.cli", "sweep", "--values", "0.5,0.6",
            "--workers", "2", *TINY, "--collisions", "400000", "--checkpoint-interval", "0.3",
            "--out", str(out), "--quiet"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    names = [point_filename("gamma", g, s) for g, s in ((0.5, 0), (0.6, 1))]
    try:
        deadline = time.time() + 180
        while not all((out / n).exists() for n in names):
            assert proc.poll() is None, proc.stderr.read()
            assert time.time() < deadline, "no checkpoints appeared"
            time.sleep(0.1)
        workers = _children(proc.pid)
        assert len(workers) >= 2
        assert proc.poll() is None, "the sweep ended before the signal: nothing tested"
        sent = time.perf_counter()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        latency = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert "rerun the same command to resume" in err
    assert latency < 20.0
    time.sleep(0.5)
    assert not [pid for pid in workers if _alive(pid)], "a worker outlived the sweep"
    saved = [read_run(out / n) for n in names]
    assert all(not r.complete and float(r.final["t"]) > 0 for r in saved)
    rows = json.loads((out / MANIFEST).read_text())["rows"]
    assert rows == [None, None]
    # the same command again resumes both points from their checkpoints
    done = subprocess.run(argv[:-1] + ["--json"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    table = json.loads(done.stdout)["rows"]
    assert [r["status"] for r in table] == ["resumed", "resumed"]
    assert [r["collisions"] for r in table] == [400_000, 400_000]


def test_an_unreachable_scheduler_leaves_the_manifest_as_it_was(tmp_path, monkeypatch):
    out = tmp_path / "s"
    first = run_sweep(tiny_base(duration=20.0), "gamma", [0.5], out_dir=out, max_workers=1,
                      progress=False)
    assert first.rows[0]["regime"]
    before = (out / MANIFEST).read_bytes()
    monkeypatch.setattr(sweep_module, "CONNECT_TIMEOUT", 2.0)
    with pytest.raises(UserInputError, match="cannot connect"):
        run_sweep(tiny_base(duration=20.0), "gamma", [0.5], out_dir=out,
                  scheduler="tcp://127.0.0.1:1", progress=False)
    assert (out / MANIFEST).read_bytes() == before


def test_a_sweep_too_short_to_classify_says_so_instead_of_failing(tmp_path):
    """``--duration 10`` at ``--sample-interval 1``: 11 samples a point, fewer than
    the estimators' 16: every row is "too short to classify" with the reason."""
    result = run_sweep(tiny_base(duration=10.0, sample_interval=1.0), "gamma", [0.5, 0.6],
                       out_dir=tmp_path / "short", max_workers=2, progress=False)
    assert [r["regime"] for r in result.rows] == [TOO_SHORT, TOO_SHORT]
    assert all("the estimators need at least 16" in r["reason"] for r in result.rows)
    assert all(r["period"] is None for r in result.rows)


def test_a_swept_file_name_never_makes_a_folder(tmp_path):
    assert point_filename("initial_file", "runs/a b.h5", 3) == "initial_file=runs_a_b.h5_seed3.h5"
    with pytest.raises(UserInputError, match="same file name"):
        sweep_module._validate(tiny_base(), "initial_file", ["a/b.h5", "a_b.h5"], [0, 0])


def test_a_swept_initial_file_runs(tmp_path):
    source = tmp_path / "start" / "a.h5"
    source.parent.mkdir()
    from granular_clock.md.run import simulate

    simulate(tiny_base(duration=5.0), out=source)
    base = tiny_base(duration=20.0, initial="file", initial_file=str(source))
    result = run_sweep(base, "initial_file", [str(source)], out_dir=tmp_path / "sw",
                       max_workers=1, progress=False)
    files = sorted(p.name for p in (tmp_path / "sw").iterdir())
    assert point_filename("initial_file", str(source), base.seed) in files
    assert all("/" not in r["file"] for r in result.rows)
    shutil.rmtree(tmp_path / "sw")
    assert not os.path.exists(tmp_path / "sw")
