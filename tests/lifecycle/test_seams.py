"""Issue "Seams that leak": the places where one session of a run hands over to the
next (a fork of a file still being written, a stop and a resume, the end of a
file, a kill during a resume's copy) keep the uninterrupted run's content.

- a fork reads one committed prefix (time series, snapshots, crossings of one
  commit) even while the source's writer goes on committing between the fork's
  reads (the writer, a child process, commits only when this test lets it);
- user actions fire as often, and at the same moments, in a stopped-and-resumed
  run as in the uninterrupted one (their triggers' state is checkpointed); a
  Sampler or SnapshotWriter of the user's is refused (it would not be written);
- a finished file's ``/crossings`` holds every crossing up to its end, its rows
  in the uninterrupted run's order, and extending it gives the longer run's file;
- ``--plot`` of a fork and a read-only run file are not replaced without
  ``--overwrite``; ``--out ""`` is refused; a disk full before the first
  checkpoint does not claim a checkpoint is kept; a kill during a resume's copy
  leaves no temporary file that later runs keep.
"""

from __future__ import annotations

import errno
import os
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest

from granular_clock.cli import main
from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError
from granular_clock.io import appender as appender_module
from granular_clock.io import read_run
from granular_clock.io.crossings import read_crossings
from granular_clock.md.crossings import compartment_counts, replay_occupancy
from granular_clock.md.geometry import compartment_of
from granular_clock.md.operations import Action, Observable, Sampler, SnapshotWriter
from granular_clock.md.run import Run, simulate
from granular_clock.md.simulation import Simulation
from granular_clock.md.triggers import EveryCollisions, Periodic

SRC = str(Path(__file__).resolve().parents[2] / "src")


def box(**changes) -> SimulationConfig:
    """A small paper-like box (half-height wall, thermal floor) that swaps discs
    often."""
    base = SimulationConfig(
        species=(Species("small", 150, 1.0), Species("big", 20, 4.0)), W=60.0, H=50.0,
        gamma=0.5, initial="random", duration=60.0, sample_interval=0.25, seed=7,
        checkpoint_interval=1e6)
    return base.replace(**changes)


FLAGS = ["--n-small", "150", "--n-big", "20", "--size-ratio", "4", "--W", "60", "--H", "50",
         "--gamma", "0.5", "--seed", "7", "--initial", "random", "--sample-interval", "0.25",
         "--quiet"]


def _start_counts(config: SimulationConfig) -> np.ndarray:
    sim = Simulation(config)
    return compartment_counts(compartment_of(sim.snapshot()["x"], config), sim.species,
                              len(config.species), config.n_compartments)


def _raw(path: Path, group: str) -> dict[str, np.ndarray]:
    """The datasets of ``group`` as h5py gives them (no package reader)."""
    with h5py.File(path, "r") as f:
        return {k: v[()] for k, v in f[group].items() if isinstance(v, h5py.Dataset)}


def _stop_times_with_pending(config: SimulationConfig, count: int,
                             after: float = 15.0) -> list[float]:
    """Stops on the sample grid after ``after`` (so that the record has rows) where a
    crossing is pending (made since the disc's last event): rare, a few stops in a
    hundred."""
    sim = Simulation(config)
    found = []
    for k in range(1, 4000):
        sim.advance(0.25 * k)
        if 0.25 * k > after and len(sim.pending_crossings()["t"]):
            found.append(0.25 * k)
            if len(found) == count:
                return found
    raise AssertionError("no stop with a pending crossing")


# ------------------------------------------------------------------ 1. fork of a live file
# The writer: the CLI with a commit after every engine call, held before each commit
# (after its rows and crossing rows are written, before the slot and the commit
# record) until the test sends a line; it reports each commit made.
WRITER = textwrap.dedent("""
    import sys
    from granular_clock.io import appender
    from granular_clock.cli import main
    orig = appender.RunAppender.checkpoint
    count = [0]
    def checkpoint(self, *args, **kwargs):
        count[0] += 1
        if count[0] > 1 and not kwargs.get("complete"):
            sys.stdin.readline()  # held here until the test says go (EOF: go on)
        orig(self, *args, **kwargs)
        print("committed", count[0], flush=True)
    appender.RunAppender.checkpoint = checkpoint
    sys.exit(main(sys.argv[1:]))
""")


def test_a_fork_of_a_running_writer_reads_one_committed_prefix(tmp_path, monkeypatch):
    source, fork = tmp_path / "w.h5", tmp_path / "fork.h5"
    config = box(duration=40.0, snapshot_interval=1.0)
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    writer = subprocess.Popen(
        [sys.executable, "-c", WRITER, "simulate", *FLAGS, "--duration", "60",
         "--snapshot-interval", "1", "--checkpoint-interval", "1e-6", "--out", str(source)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)

    def commits(k: int) -> None:
        for _ in range(k):
            writer.stdin.write("go\n")
            writer.stdin.flush()
            line = writer.stdout.readline()
            assert line.startswith("committed"), line

    try:
        assert writer.stdout.readline().startswith("committed 1")  # t = 0
        commits(40)  # some time units in, with crossings; held before the next commit
        # the worst writer: it commits again whenever the fork looks at the commit
        # record a second time (a fork that reads twice sees two commits)
        orig = appender_module.read_commit
        looks = [0]

        def read_commit(f):
            if Path(f.filename).resolve() == source.resolve():
                looks[0] += 1
                if looks[0] > 1:
                    commits(12)
            return orig(f)

        monkeypatch.setattr(appender_module, "read_commit", read_commit)
        with h5py.File(source, "r", swmr=True) as f:  # the writer is still running
            assert not f.attrs.get("complete")
        forked = simulate(config, out=fork, resume=source, handle_signals=False)
        monkeypatch.undo()
    finally:
        writer.stdin.close()
        writer.wait(timeout=600)
        writer.stdout.close()
    assert writer.returncode == 0
    reference = simulate(config, out=tmp_path / "ref.h5", handle_signals=False)
    assert len(reference.crossings["t"]) > 50
    for key, value in reference.crossings.items():
        np.testing.assert_array_equal(read_crossings(fork)[key], value, err_msg=key)
        np.testing.assert_array_equal(forked.crossings[key], value, err_msg=key)
    a, b = read_run(fork), read_run(tmp_path / "ref.h5")
    for key, value in b.timeseries.items():
        if key != "event_kinds":
            np.testing.assert_array_equal(a.timeseries[key], value, err_msg=key)
    assert len(b.snapshots["t"]) == 41
    for key in ("t", "x", "y", "vx", "vy"):
        np.testing.assert_array_equal(a.snapshots[key], b.snapshots[key], err_msg=key)


# --------------------------------------------------------- 3. operations across a resume
def fire_on_collisions(run):
    run.seen.append(("collisions", run.sim.time, run.sim.collisions))


def fire_on_time(run):
    run.seen.append(("time", run.sim.time, run.sim.collisions))


def _session(path: Path, duration: float, resume: bool, seen: list) -> None:
    run = Run(box(duration=duration), out=path, resume=resume, handle_signals=False)
    run.seen = seen
    run.add(Action(fire_on_collisions, EveryCollisions(500)))
    run.add(Action(fire_on_time, Periodic(2.5, phase=0.5)))
    run.run()


@pytest.mark.parametrize("stop", [10.5, 11.3])  # on the action's grid, and off it
def test_actions_fire_in_a_resumed_run_as_in_the_uninterrupted_one(tmp_path, stop):
    whole: list = []
    _session(tmp_path / "whole.h5", 30.0, False, whole)
    parts: list = []
    _session(tmp_path / "parts.h5", stop, False, parts)
    _session(tmp_path / "parts.h5", 30.0, True, parts)
    for kind in ("collisions", "time"):
        a = [s for s in whole if s[0] == kind]
        b = [s for s in parts if s[0] == kind]
        assert len(a) >= 4
        assert b == a, kind
    # never twice at one moment (the resume point included)
    times = [s[1] for s in parts if s[0] == "time"]
    assert len(set(times)) == len(times)


def test_a_resumed_periodic_action_never_fires_twice_at_the_resume_point(tmp_path):
    """The run stops at a time of the action's grid (it fires there, at the end);
    the resumed run must not fire there again."""
    seen: list = []
    for end, resume in ((10.5, False), (15.0, True)):
        run = Run(box(duration=end), out=tmp_path / "run.h5", resume=resume,
                  handle_signals=False)
        run.seen = seen
        run.add(Action(fire_on_time, Periodic(2.5, phase=0.5)))
        run.run()
    assert [s[1] for s in seen] == [0.5 + 2.5 * k for k in range(6)]


def test_a_resumed_run_keeps_the_actions_state_through_several_stops(tmp_path):
    whole: list = []
    _session(tmp_path / "whole.h5", 30.0, False, whole)
    parts: list = []
    for k, end in enumerate((5.5, 10.5, 20.0, 30.0)):
        _session(tmp_path / "parts.h5", end, k > 0, parts)
    assert parts == whole


@pytest.mark.parametrize("make", [
    lambda: Sampler(Periodic(1.0), [Observable("k", lambda sim, obs: sim.time)]),
    lambda: SnapshotWriter(Periodic(1.0)),
])
def test_a_sampler_or_snapshot_writer_of_ones_own_is_refused(tmp_path, make):
    run = Run(box(duration=5.0), out=tmp_path / "run.h5")
    with pytest.raises(UserInputError, match="would not be written"):
        run.add(make())
    with pytest.raises(UserInputError, match="would not be written"):
        simulate(box(duration=5.0), out=tmp_path / "other.h5", operations=[make()])
    assert not (tmp_path / "other.h5").exists()


# ------------------------------------------------------------- 6. the crossing record
def test_a_finished_file_holds_every_crossing_to_its_end(tmp_path):
    """Read without the package: the rows of ``/crossings`` replay the occupancy at
    every sample, the last included, and are the uninterrupted in-memory record."""
    end = _stop_times_with_pending(box(), 1)[0]
    config = box(duration=end)
    path = tmp_path / "run.h5"
    simulate(config, out=path, handle_signals=False)
    rows = _raw(path, "crossings")
    rows.pop("crossing")
    series = _raw(path, "timeseries")
    replayed = replay_occupancy(_start_counts(config), rows, series["t"])
    np.testing.assert_array_equal(replayed[-1], series["occupancy"][-1])
    np.testing.assert_array_equal(replayed, series["occupancy"])
    in_memory = simulate(config, handle_signals=False).crossings
    for key, value in in_memory.items():
        np.testing.assert_array_equal(rows[key], value, err_msg=key)


def test_crossing_rows_of_a_resumed_run_are_the_uninterrupted_runs_in_order(tmp_path):
    middle = _stop_times_with_pending(box(), 1)[0]
    end = _stop_times_with_pending(box(), 1, after=middle + 10.0)[0]
    whole = tmp_path / "whole.h5"
    simulate(box(duration=end, checkpoint_interval=1e-6), out=whole, handle_signals=False)
    parts = tmp_path / "parts.h5"
    simulate(box(duration=middle), out=parts, handle_signals=False)
    simulate(box(duration=end), out=parts, resume=True, handle_signals=False)
    a, b = _raw(whole, "crossings"), _raw(parts, "crossings")
    assert len(a["t"]) > 50
    for key, value in a.items():
        np.testing.assert_array_equal(b[key], value, err_msg=key)
    assert np.all(np.diff(a["t"]) >= 0)


def test_an_extended_finished_run_is_the_longer_run(tmp_path):
    """All datasets: a finished run (ending with crossings pending) extended with
    ``--resume --duration`` longer gives the longer uninterrupted run's file."""
    end = _stop_times_with_pending(box(), 1)[0]
    longer = end + 7.0
    short, straight = tmp_path / "short.h5", tmp_path / "straight.h5"
    flags = [*FLAGS, "--snapshot-interval", "1"]
    assert main(["simulate", *flags, "--duration", str(end), "--out", str(short)]) == 0
    assert main(["simulate", "--resume", str(short), "--duration", str(longer), "--quiet"]) == 0
    # the straight run commits after every engine call: where commits fall changes nothing
    assert main(["simulate", *flags, "--duration", str(longer), "--checkpoint-interval", "1e-6",
                 "--out", str(straight)]) == 0
    for group in ("timeseries", "snapshots", "crossings", "final"):
        a, b = _raw(straight, group), _raw(short, group)
        assert sorted(a) == sorted(b), group
        for key, value in a.items():
            np.testing.assert_array_equal(b[key], value, err_msg=f"{group}/{key}")
    x, y = read_run(short, load_checkpoint=True), read_run(straight, load_checkpoint=True)
    for key, value in y.checkpoint.items():
        np.testing.assert_array_equal(x.checkpoint[key], value, err_msg=key)


# -------------------------------------------------------- 4. nothing replaced unasked
def _one_line_refusal(capsys, status: int, message: str) -> None:
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granular-clock: error: "), err
    assert message in lines[0], err


@pytest.fixture(scope="module")
def short_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("short") / "run.h5"
    assert main(["simulate", *FLAGS, "--duration", "3", "--out", str(path)]) == 0
    return path


def test_a_forks_plot_is_not_replaced_without_overwrite(tmp_path, short_run, capsys):
    source = tmp_path / "run.h5"
    source.write_bytes(short_run.read_bytes())
    plot = tmp_path / "plot.png"
    plot.write_bytes(b"not to be lost")
    fork = tmp_path / "fork.h5"
    status = main(["simulate", "--resume", str(source), "--out", str(fork), "--duration", "5",
                   "--plot", str(plot), "--quiet"])
    _one_line_refusal(capsys, status, "--plot")
    assert plot.read_bytes() == b"not to be lost" and not fork.exists()
    assert main(["simulate", "--resume", str(source), "--out", str(fork), "--duration", "5",
                 "--plot", str(plot), "--quiet", "--overwrite"]) == 0
    assert plot.read_bytes() != b"not to be lost"


def test_a_read_only_run_file_is_not_resumed_in_place_without_overwrite(tmp_path, short_run,
                                                                          capsys):
    path = tmp_path / "run.h5"
    path.write_bytes(short_run.read_bytes())
    path.chmod(0o444)
    before = path.read_bytes()
    status = main(["simulate", "--resume", str(path), "--duration", "5", "--quiet"])
    _one_line_refusal(capsys, status, "read-only")
    assert path.read_bytes() == before and stat.S_IMODE(path.stat().st_mode) == 0o444
    # the Python API refuses it the same way unless asked to overwrite
    with pytest.raises(UserInputError, match="read-only"):
        simulate(box(duration=5.0), out=path, resume=True, overwrite=False)
    assert main(["simulate", "--resume", str(path), "--duration", "5", "--quiet",
                 "--overwrite"]) == 0
    assert read_run(path).final["t"] == 5.0


# ----------------------------------------------------------------- 13. other seams
@pytest.mark.parametrize("flag", ["--out", "--resume", "--plot"])
def test_an_empty_file_name_is_refused(tmp_path, monkeypatch, capsys, flag):
    monkeypatch.chdir(tmp_path)
    argv = ["simulate", *FLAGS, "--duration", "1"]
    argv += [flag, ""] if flag != "--plot" else ["--out", "x.h5", "--plot", ""]
    status = main(argv)
    _one_line_refusal(capsys, status, f"{flag}: the file name is empty")
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_before_the_first_checkpoint_claims_no_checkpoint(tmp_path, monkeypatch,
                                                                      capsys):
    def full(self, nbytes):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(appender_module.RunAppender, "ensure_space", full)
    status = main(["simulate", *FLAGS, "--duration", "2", "--out", str(tmp_path / "run.h5")])
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "cannot write the run file" in lines[0], err
    assert "checkpoint is kept" not in lines[0]
    assert "no checkpoint" in lines[0]


# The child: a resume held while it copies the source into its temporary file.
REBUILD = textwrap.dedent("""
    import sys
    from granular_clock.io import appender
    from granular_clock.cli import main
    orig = appender.RunAppender._build
    def _build(self, *args):
        orig(self, *args)
        print("copying", flush=True)
        sys.stdin.readline()
    appender.RunAppender._build = _build
    sys.exit(main(sys.argv[1:]))
""")


def test_a_kill_during_a_resumes_copy_leaves_no_lasting_temporary_file(tmp_path, short_run):
    path = tmp_path / "run.h5"
    path.write_bytes(short_run.read_bytes())
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    child = subprocess.Popen(
        [sys.executable, "-c", REBUILD, "simulate", "--resume", str(path), "--duration", "5",
         "--quiet"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert child.stdout.readline().strip() == "copying"
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
        child.stdin.close()
        child.stdout.close()
    stale = [p for p in tmp_path.iterdir() if ".tmp-" in p.name]
    assert [p.name for p in stale] == [f".run.h5.tmp-{child.pid}"]
    # another process's temporary file, alive, is left alone
    alive = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"],
                             stdin=subprocess.PIPE)
    theirs = tmp_path / f".run.h5.tmp-{alive.pid}"
    theirs.write_bytes(b"being written")
    try:
        assert main(["simulate", "--resume", str(path), "--duration", "5", "--quiet"]) == 0
        left = sorted(p.name for p in tmp_path.iterdir() if ".tmp-" in p.name)
        assert left == [theirs.name]
    finally:
        alive.stdin.close()
        alive.wait()
    assert read_run(path).final["t"] == 5.0
