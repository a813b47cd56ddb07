"""Issue 11: ``kill -9`` at any moment never leaves an unreadable file, loses
nothing before the last checkpoint, and resume gives the uninterrupted trajectory
bit for bit; a full disk gives a clear error and keeps the last good state.

The victims are child processes running ``simulate`` with a checkpoint after
every call into the engine and a snapshot every 0.5 time units, so that kills
land in every phase of the run.  Four of them kill themselves at a chosen point
inside the writer (while a snapshot is half appended, between a checkpoint's
state and its commit record, just after a commit record reached the disk,
while a resumed file is being rebuilt); the others are killed by this process after a delay drawn
from a seeded generator.  Each resume continues the killed file, so the file
goes through every kill in turn; after each, the file must read, and its
committed time may only have grown.
"""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from granular_clock.cli import main
from granular_clock.io import read_run
from granular_clock.io.crossings import read_crossings

FLAGS = ["--n-small", "120", "--n-big", "24", "--size-ratio", "4", "--W", "60", "--H", "50",
         "--gamma", "0.5", "--seed", "5", "--sample-interval", "0.5",
         "--snapshot-interval", "0.5", "--quiet"]
#: The victims never end by themselves; the finished run goes this far past the
#: last kill's checkpoint.
BEYOND = 40.0

# The child: the CLI, with the writer patched to SIGKILL itself at one chosen
# point (``where``) on its ``n``-th passage there.
CHILD = textwrap.dedent("""
    import os, signal, sys
    from granular_clock.io import appender
    where, n = sys.argv[1], int(sys.argv[2])
    count = [0]

    def die_on(k):
        count[0] += 1
        if count[0] == k:
            os.kill(os.getpid(), signal.SIGKILL)

    if where == "frames":
        def append_frames(self, frames, _orig=appender.RunAppender.append_frames):
            if int(frames["t"].shape[0]):
                for name, dataset in self._frames.items():
                    dataset.resize(self.n_frames + int(frames["t"].shape[0]), axis=0)
                    die_on((n - 1) * len(self._frames) + 3)  # half-way through
            _orig(self, frames)
        appender.RunAppender.append_frames = append_frames
    elif where in ("before_commit", "after_commit"):
        orig = appender.RunAppender._write_commit
        def _write_commit(self, *args, _orig=orig):
            if where == "before_commit":
                die_on(n)
            _orig(self, *args)
            if where == "after_commit":
                die_on(n)
        appender.RunAppender._write_commit = _write_commit
    elif where == "after_flush":  # the k-th flush of the file: what is on disk then
        import h5py
        orig = h5py.File.flush
        def flush(self, _orig=orig):
            _orig(self)
            die_on(n)
        h5py.File.flush = flush
    elif where == "rebuild":
        orig = appender.RunAppender._build
        def _build(self, *args, _orig=orig):
            _orig(self, *args)
            os.kill(os.getpid(), signal.SIGKILL)  # before the rename onto the file
        appender.RunAppender._build = _build
    from granular_clock.cli import main
    sys.exit(main(sys.argv[3:]))
""")


def _victim(path: Path, where: str, n: int, resume: bool) -> subprocess.Popen:
    args = ["simulate", *FLAGS, "--duration", "1e9", "--checkpoint-interval", "0.02"]
    args += ["--resume", str(path)] if resume else ["--out", str(path)]
    return subprocess.Popen([sys.executable, "-c", CHILD, where, str(n), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _committed_time(path: Path) -> float:
    run = read_run(path)  # must read, whatever the moment of the kill
    assert not run.complete
    assert run.n_samples == len(run.timeseries["t"])
    t = float(run.final["t"])
    if run.n_samples:
        assert run.timeseries["t"][-1] <= t + 1e-12
    return t


def _wait_for_file(path: Path, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    start = time.time()
    while not path.exists():
        if proc.poll() is not None or time.time() - start > timeout:
            raise AssertionError(f"no run file appeared: {proc.poll()} "
                                 f"{proc.stderr.read() if proc.stderr else ''}")
        time.sleep(0.02)


def test_kill_at_any_moment_then_resume_gives_the_uninterrupted_run(tmp_path):
    path = tmp_path / "victim.h5"
    rng = np.random.default_rng(11)
    # compile the kernels here first (into the numba cache the victims read), so that
    # no victim spends its life compiling on a cold cache
    assert main(["simulate", *FLAGS, "--duration", "2", "--out", str(tmp_path / "warm.h5")]) == 0
    # first run: killed half-way through appending its 3rd batch of snapshots
    proc = _victim(path, "frames", 3, resume=False)
    proc.wait(timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read()
    times = [_committed_time(path)]
    # a killed file is still marked as being written: the tools open it anyway
    assert main(["info", str(path)]) == 0
    with pytest.raises(OSError, match="already open for write"):
        h5py.File(path, "r")
    with h5py.File(path, "r", swmr=True) as f:
        assert f["timeseries/t"].shape[0] >= read_run(path).n_samples
    # a resumed victim flushes once when its file is built, then twice a checkpoint
    # (after the state, after the commit record): flush 8 lands between a state and
    # its commit, flush 11 just after a commit reached the disk
    plan = [("before_commit", 4), ("random", 0), ("after_flush", 8), ("after_commit", 6),
            ("after_flush", 11), ("rebuild", 1), ("random", 0)]
    for where, n in plan:
        before = path.read_bytes() if where == "rebuild" else None
        proc = _victim(path, where, n, resume=True)
        if where == "random":
            time.sleep(rng.uniform(0.2, 2.5))  # start-up, rebuild or the loop
            proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=300)
        assert proc.returncode == -signal.SIGKILL, (where, proc.stderr.read())
        if before is not None:  # killed before the rebuilt file replaced it
            assert path.read_bytes() == before
        times.append(_committed_time(path))
        assert times[-1] >= times[-2], (where, times)
    assert times[-1] > times[0]
    # no temporary file is mistaken for the run; finish the run
    end = str(0.5 * int(times[-1] / 0.5) + BEYOND)
    assert main(["simulate", "--resume", str(path), "--duration", end, "--quiet"]) == 0
    reference = tmp_path / "reference.h5"
    assert main(["simulate", *FLAGS, "--duration", end, "--out", str(reference)]) == 0
    a, b = read_run(path, load_checkpoint=True), read_run(reference, load_checkpoint=True)
    assert a.complete and b.complete
    for key, value in b.timeseries.items():
        if key != "event_kinds":
            np.testing.assert_array_equal(np.asarray(a.timeseries[key]), np.asarray(value),
                                          err_msg=key)
    for key in ("t", "x", "y", "vx", "vy"):
        np.testing.assert_array_equal(a.snapshots[key], b.snapshots[key], err_msg=key)
    for key in ("x", "y", "vx", "vy", "t"):
        np.testing.assert_array_equal(a.final[key], b.final[key], err_msg=key)
    for key, value in b.checkpoint.items():
        np.testing.assert_array_equal(a.checkpoint[key], value, err_msg=key)
    # the crossing record too: no row lost or written twice by the kills
    xa, xb = read_crossings(path), read_crossings(reference)
    assert len(xb["t"]) > 0
    for key, value in xb.items():
        np.testing.assert_array_equal(xa[key], value, err_msg=f"crossings/{key}")
    actions = [h["action"] for h in a.attrs["history"]]
    # a victim killed before its rebuilt file replaced the old one left no entry
    assert actions[0] == "start" and 3 <= actions.count("resume") <= len(plan) + 1


def _small_tmpfs(path: Path, size: str) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    path.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True)
    return done.returncode == 0


def test_a_full_disk_gives_a_clear_error_and_keeps_the_last_good_state(tmp_path, capsys):
    disk = tmp_path / "disk"
    if not _small_tmpfs(disk, "12m"):
        pytest.skip("a small tmpfs needs root and mount here (CI runs as root)")
    try:
        path = disk / "run.h5"
        # 600 discs x 4 fields x 8 bytes per snapshot, one every 0.05: the disk
        # fills within a few hundred snapshots
        status = main(["simulate", "--quiet", "--duration", "1e6", "--snapshot-interval",
                       "0.05", "--checkpoint-interval", "1e-6", "--out", str(path)])
        err = capsys.readouterr().err
        assert status == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "cannot write the run file" in lines[0], err
        assert "last checkpoint is kept" in lines[0]
        run = read_run(path, load_checkpoint=True)
        assert not run.complete and run.n_samples > 0
        assert run.snapshots is not None and len(run.snapshots["t"]) > 10
        with h5py.File(path, "r", swmr=True) as f:
            assert f["snapshots/x"].shape[0] >= len(run.snapshots["t"])
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
