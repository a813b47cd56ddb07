"""Batch use: signals are served whatever the dynamics, log lines without a
terminal, a damaged checkpoint refused rather than looping for ever, a closed
pipe ends a command quietly."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from granular_clock.cli import main
from granular_clock.io import read_run

SMALL = ["--n-small", "120", "--n-big", "24", "--size-ratio", "4", "--W", "60", "--H", "50",
         "--seed", "3", "--sample-interval", "2"]


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "granular_clock.cli", *args]


def _wait_for(path: Path, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    start = time.time()
    while not path.exists():
        if proc.poll() is not None:
            raise AssertionError(f"ended early with {proc.returncode}: {proc.stderr.read()}")
        if time.time() - start > timeout:
            raise AssertionError(f"{path} never appeared")
        time.sleep(0.1)


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_are_served_when_the_bed_makes_no_collisions(tmp_path, signum, status):
    """Issue 11, case 6: at gamma = 1e-20 the bed freezes onto the floor and the
    loop makes floor events without collisions (and almost without time: a disc
    the floor sends off lands again after ~3e-10); the event budget brings it back
    to Python, which saves and stops within seconds.  The run is still going when
    signalled (duration 10 is out of its reach).  (gamma = 1e-30, used before, is
    now refused up front: its bounces, 1.4e-14, are below the clock's resolution
    at t = 10.)"""
    out = tmp_path / "cold.h5"
    proc = subprocess.Popen(
        _cli("simulate", *SMALL, "--gamma", "1e-20", "--duration", "10",
             "--checkpoint-interval", "0.3", "--out", str(out), "--quiet"),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        _wait_for(out, proc)
        time.sleep(0.5)
        assert proc.poll() is None, "the run ended before the signal: nothing tested"
        sent = time.perf_counter()
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=30)
        latency = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    assert "checkpoint saved" in err
    assert latency < 10.0  # 0.1 s a call into the loop, plus saving and exit
    run = read_run(out)
    assert not run.complete and float(run.final["t"]) < 10.0


def test_progress_is_logged_when_stderr_is_not_a_terminal(tmp_path):
    out = tmp_path / "log.h5"
    proc = subprocess.run(
        _cli("simulate", *SMALL, "--gamma", "0.5", "--duration", "150", "--log-interval",
             "0.05", "--out", str(out)),
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if "granular-clock: t = " in line]
    assert lines, proc.stderr
    assert "collisions/s, ETA" in lines[0]


def test_a_damaged_event_queue_is_refused_not_run_for_ever(tmp_path, capsys):
    """Issue 11, case 6: a checkpoint whose ``tree`` is zeroed made --resume hang."""
    path = tmp_path / "run.h5"
    assert main(["simulate", *SMALL, "--gamma", "0.5", "--duration", "10", "--quiet",
                 "--out", str(path)]) == 0
    _zero_committed_tree(path, restamp=True)  # checksums made to agree: the engine's check
    before = path.read_bytes()
    status = main(["simulate", "--resume", str(path), "--duration", "20", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert "event queue" in err and len(err.strip().splitlines()) == 1
    assert path.read_bytes() == before


def _zero_committed_tree(path, restamp: bool) -> None:
    """Zero the event queue of the committed checkpoint; with ``restamp`` also
    rewrite the checksums so that only the engine's own check can notice."""
    from granular_clock.io.appender import _C, _commit_crc, _crc, read_commit

    with h5py.File(path, "r+") as f:
        commit = read_commit(f)
        slot = f[f"checkpoint/slot{commit['slot']}"]
        slot["tree"][...] = 0
        if restamp:
            fields = f["checkpoint/commit"][()]
            fields[_C["slot_crc"]] = _crc({k: slot[k][()] for k in slot})
            fields[_C["commit_crc"]] = _commit_crc(fields)
            f["checkpoint/commit"][...] = fields


def test_a_checkpoint_damaged_on_disk_is_refused_by_its_checksum(tmp_path, capsys):
    """Bytes of the committed checkpoint changed behind the writer's back: the slot's
    CRC-32 no longer matches, and resume says so in one line (exit 2)."""
    path = tmp_path / "run.h5"
    assert main(["simulate", *SMALL, "--gamma", "0.5", "--duration", "10", "--quiet",
                 "--out", str(path)]) == 0
    _zero_committed_tree(path, restamp=False)
    before = path.read_bytes()
    status = main(["simulate", "--resume", str(path), "--duration", "20", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert "checksum mismatch" in err and len(err.strip().splitlines()) == 1
    assert path.read_bytes() == before


def test_info_into_a_closed_pipe_ends_quietly(tmp_path):
    path = tmp_path / "run.h5"
    assert main(["simulate", *SMALL, "--gamma", "0.5", "--duration", "4", "--quiet",
                 "--out", str(path)]) == 0
    # `info run.h5 | head -1`: the reader leaves after one line
    info = subprocess.Popen(_cli("info", str(path)), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    info.stdout.readline()
    info.stdout.close()
    err = info.stderr.read().decode()
    info.wait(timeout=60)
    assert "Traceback" not in err, err


def test_the_event_budget_does_not_change_the_trajectory():
    """Cutting the loop by an event budget (here every 37 events) changes nothing:
    stopping changes no disc state."""
    from granular_clock.config import SimulationConfig, Species
    from granular_clock.md.simulation import STOPPED_BY_EVENTS, Simulation

    config = SimulationConfig(species=(Species("small", 120, 1.0), Species("big", 24, 4.0)),
                              W=60.0, H=50.0, gamma=0.5, duration=10.0, seed=3)
    a, b = Simulation(config), Simulation(config)
    a.advance(10.0)
    calls = 0
    while b.step(10.0, max_events=37) == STOPPED_BY_EVENTS:
        calls += 1
    assert calls > 100
    for key in ("fdisc", "idisc", "counts", "clock", "rng"):
        np.testing.assert_array_equal(a.state_dict()[key], b.state_dict()[key])
