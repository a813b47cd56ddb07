"""A failed or killed write never damages the previous run file."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import granular_clock.io.runfile as runfile
from granular_clock.io import read_run, write_run


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name != "run.h5")


@pytest.mark.parametrize("stage", ["_write_snapshots", "_write_final", "_write_checkpoint"])
def test_a_write_failing_midway_keeps_the_old_file_and_no_temporary(
    tmp_path, small_config, make_run_data, monkeypatch, stage
):
    path = tmp_path / "run.h5"
    write_run(path, **make_run_data(small_config, n_samples=10))
    before = path.read_bytes()

    def crash(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(runfile, stage, crash)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_run(path, **make_run_data(small_config, n_samples=20))

    assert path.read_bytes() == before
    assert read_run(path).n_samples == 10
    assert _leftovers(tmp_path) == []


def test_a_failing_rename_keeps_the_old_file(tmp_path, small_config, make_run_data, monkeypatch):
    path = tmp_path / "run.h5"
    write_run(path, **make_run_data(small_config, n_samples=10))
    before = path.read_bytes()

    def refuse(src, dst):
        raise OSError("rename refused")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(OSError, match="rename refused"):
        write_run(path, **make_run_data(small_config, n_samples=20))
    assert path.read_bytes() == before
    assert _leftovers(tmp_path) == []


def test_the_new_file_is_fsynced_before_the_rename(
    tmp_path, small_config, make_run_data, monkeypatch
):
    order = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (order.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(
        os, "replace", lambda a, b: (order.append("replace"), real_replace(a, b))[1]
    )
    write_run(tmp_path / "run.h5", **make_run_data(small_config))
    assert order[:2] == ["fsync", "replace"]


CHILD = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from conftest import make_run_data
    from granular_clock.config import SimulationConfig
    from granular_clock.io import write_run

    config = SimulationConfig()
    kwargs = make_run_data(config, n_samples=20000, n_frames=40)
    i = 0
    while True:
        kwargs["extra_attrs"] = {{"iteration": i}}
        write_run({path!r}, **kwargs)
        if i == 0:
            print("ready", flush=True)
        i += 1
    """
)


def test_sigkill_during_writes_leaves_a_readable_file(tmp_path):
    path = tmp_path / "run.h5"
    code = CHILD.format(tests=os.path.dirname(__file__), path=str(path))
    rng = np.random.default_rng(0)
    for _ in range(3):
        child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        try:
            assert child.stdout.readline().strip() == "ready"
            time.sleep(rng.uniform(0.05, 0.4))
        finally:
            child.send_signal(signal.SIGKILL)
            child.wait()
            child.stdout.close()
        run = read_run(path)  # never a FileFormatError
        assert run.n_samples == 20000
        assert run.attrs["iteration"] >= 0
    # The killed writer may leave its own temporary file, never a damaged target.
    assert all(p.name.startswith(".run.h5.tmp-") for p in tmp_path.iterdir() if p != path)


def test_the_next_write_removes_the_temporary_files_of_dead_writers(tmp_path):
    """A writer killed during its write leaves ``.<name>.tmp-<pid>``; the next atomic
    write of the same file removes it, and leaves a live writer's, this process's
    and other files' temporaries alone."""
    from granular_clock.io.atomic import atomic_write

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    alive = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"],
                             stdin=subprocess.PIPE)
    try:
        names = [f".out.bin.tmp-{dead.pid}", f".out.bin.tmp-{alive.pid}",
                 f".other.bin.tmp-{dead.pid}", ".out.bin.tmp-notapid"]
        for name in names:
            (tmp_path / name).write_bytes(b"left")
        with atomic_write(tmp_path / "out.bin") as tmp:
            tmp.write_bytes(b"new")
        assert (tmp_path / "out.bin").read_bytes() == b"new"
        assert sorted(p.name for p in tmp_path.iterdir() if p.name != "out.bin") == sorted(
            names[1:])
    finally:
        alive.stdin.close()
        alive.wait()
