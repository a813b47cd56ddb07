"""Runs, checkpoints and resume: the trajectory is independent of interruptions."""

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from granular_clock.cli import main
from granular_clock.config import SimulationConfig, Species
from granular_clock.io import read_run
from granular_clock.md.run import simulate


def small_config(**changes) -> SimulationConfig:
    base = SimulationConfig(
        species=(Species("small", 120, 1.0), Species("big", 24, 4.0)),
        W=60.0,
        H=50.0,
        gamma=0.5,
        duration=60.0,
        sample_interval=2.0,
        snapshot_interval=20.0,
        seed=3,
    )
    return base.replace(**changes)


def assert_same_run(a, b):
    for key in ("t", "n_left", "temperature", "mean_height", "collisions", "events"):
        np.testing.assert_array_equal(np.asarray(a.timeseries[key]), np.asarray(b.timeseries[key]))
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(a.final[key], b.final[key])


def test_resume_gives_the_identical_final_state(tmp_path):
    config = small_config()
    whole = simulate(config, out=tmp_path / "whole.h5")
    part = tmp_path / "part.h5"
    simulate(config.replace(duration=27.3), out=part)
    resumed = simulate(config, out=part, resume=True)
    assert resumed.collisions_this_session > 0
    assert_same_run(whole, resumed)
    assert_same_run(whole, read_run(part))
    np.testing.assert_array_equal(whole.snapshots["x"], read_run(part).snapshots["x"])


def test_resume_refuses_a_different_configuration(tmp_path):
    path = tmp_path / "run.h5"
    simulate(small_config(duration=4.0), out=path)
    with pytest.raises(ValueError, match="different configuration.*gamma"):
        simulate(small_config(gamma=0.7), out=path, resume=True)


def test_resume_cannot_go_back_in_time(tmp_path):
    path = tmp_path / "run.h5"
    simulate(small_config(duration=10.0), out=path)
    with pytest.raises(ValueError, match="already at t = 10"):
        simulate(small_config(duration=5.0), out=path, resume=True)


def test_collision_budget_stops_the_run():
    result = simulate(small_config(duration=None, collisions=5000))
    assert result.stopped_by == "collisions"
    assert result.final["t"] > 0
    assert result.timeseries["collisions"][-1] <= 5000


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "granular_clock.cli", "simulate", *args]


SMALL_FLAGS = ["--n-small", "120", "--n-big", "24", "--size-ratio", "4", "--W", "60",
               "--H", "50", "--gamma", "0.5", "--seed", "3", "--sample-interval", "2",
               "--quiet"]


def _wait_for_checkpoint(path: Path, proc: subprocess.Popen, t_min: float,
                         timeout: float = 120.0) -> None:
    """Return once the checkpoint in ``path`` has reached simulated time ``t_min``.

    The signal condition is simulated time, read from the file; ``timeout`` only
    guards against a hung child and never decides the outcome of a passing run.
    """
    start = time.time()
    while time.time() - start < timeout:
        if path.exists():
            try:
                data = read_run(path)
            except ValueError:
                data = None  # not written yet (the write itself is atomic)
            if data is not None and float(data.final["t"]) >= t_min:
                return
        if proc.poll() is not None:
            raise AssertionError(f"simulation ended early: {proc.returncode}")
        time.sleep(0.05)
    raise AssertionError(f"no checkpoint at t >= {t_min} appeared")


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM])
def test_killed_run_resumes_to_the_uninterrupted_trajectory(tmp_path, signum):
    """A run killed (SIGKILL) or stopped (SIGTERM) mid-way resumes to the uninterrupted
    trajectory, bit for bit.

    No wall-clock assumption: the victim runs without end (``--duration 1e9``) and
    checkpoints after every chunk of compiled work (``--checkpoint-interval 1e-6``
    s, i.e. at every sample, t = 2, 4, ...); it is signalled once the checkpoint in
    its file reports simulated time ``t >= 20``.  However far it got before the
    signal landed, the reference is run *afterwards* to ``t_saved + 30``, so the
    comparison always covers 30 time units after the resume point.
    """
    victim = tmp_path / "victim.h5"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        _cli(*SMALL_FLAGS, "--duration", "1e9", "--checkpoint-interval", "1e-6",
             "--out", str(victim)),
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        _wait_for_checkpoint(victim, proc, t_min=20.0)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    if signum == signal.SIGTERM:
        assert proc.returncode == 128 + signal.SIGTERM
        assert "checkpoint saved" in err
    else:
        assert proc.returncode == -signal.SIGKILL
    saved = read_run(victim)
    assert not saved.complete
    t_saved = float(saved.final["t"])
    assert t_saved >= 20.0
    duration = str(2.0 * math.ceil(t_saved / 2.0) + 30.0)
    reference = tmp_path / "reference.h5"
    assert main(["simulate", *SMALL_FLAGS, "--duration", duration, "--out", str(reference)]) == 0
    # resume with the reference's duration: the trajectory must be the same
    assert main(["simulate", "--resume", str(victim), "--duration", duration, "--quiet"]) == 0
    a, b = read_run(reference), read_run(victim)
    assert b.complete
    assert float(a.final["t"]) == float(b.final["t"]) == float(duration)
    for key in ("t", "n_left", "temperature", "collisions"):
        np.testing.assert_array_equal(a.timeseries[key], b.timeseries[key])
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(a.final[key], b.final[key])


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--alpha", "1.3"], "alpha must be in (0, 1], got 1.3"),
        (["--gamma", "-1"], "gamma must be a positive number, got -1.0"),
        (["--n-small", "0"], "count must be a positive integer"),
        (["--n-small", "100000", "--W", "20", "--H", "20"], "do not fit"),
    ],
)
def test_bad_input_is_one_line_and_exit_status_2(tmp_path, capsys, flags, message):
    status = main(["simulate", *flags, "--duration", "1", "--quiet",
                   "--out", str(tmp_path / "x.h5")])
    err = capsys.readouterr().err
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.h5").exists()


def test_resume_of_a_missing_or_foreign_file_is_refused(tmp_path, capsys):
    assert main(["simulate", "--resume", str(tmp_path / "none.h5"), "--quiet"]) == 2
    foreign = tmp_path / "foreign.h5"
    foreign.write_bytes(b"not an hdf5 file at all")
    assert main(["simulate", "--resume", str(foreign), "--quiet"]) == 2
    assert foreign.read_bytes() == b"not an hdf5 file at all"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2


def test_unknown_config_key_is_refused(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text("gamma = 0.5\nalpah = 0.9\n")
    assert main(["simulate", "--config", str(path), "--quiet",
                 "--out", str(tmp_path / "x.h5")]) == 2
    assert "unknown configuration keys: ['alpah']" in capsys.readouterr().err


def test_a_run_can_start_from_the_final_state_of_another(tmp_path):
    first = tmp_path / "first.h5"
    done = simulate(small_config(duration=20.0), out=first)
    follow = small_config(duration=10.0, gamma=0.8, initial="file", initial_file=str(first))
    result = simulate(follow)
    snapshots = result.snapshots
    # the first snapshot (t = 0) is the first run's final state
    for key in ("x", "y"):
        np.testing.assert_array_equal(snapshots[key][0], done.final[key])
    assert result.timeseries["t"][0] == 0.0 and result.final["t"] == 10.0
    # other discs, or a box they do not fit, are refused
    with pytest.raises(ValueError, match="other discs"):
        simulate(follow.replace(species=(Species("small", 100, 1.0), Species("big", 24, 4.0))))
    with pytest.raises(ValueError, match="do not fit this box"):
        simulate(follow.replace(W=30.0))


def test_an_existing_run_file_is_not_overwritten_without_asking(tmp_path, capsys):
    out = tmp_path / "run.h5"
    flags = ["simulate", *SMALL_FLAGS, "--duration", "2", "--out", str(out)]
    assert main(flags) == 0
    before = out.read_bytes()
    assert main(flags) == 2
    assert "exists; continue it with --resume" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert main([*flags, "--overwrite"]) == 0
