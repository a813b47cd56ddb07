"""First runs: ``granular-clock warmup`` fills numba's cache, a run on a cold cache
says it compiles (one line on stderr, before compiling), the command line's default
cache folder is the Makefile's, and the batch log lines count neither the
compilation nor a missing duration."""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granular_clock.config import SimulationConfig
from granular_clock.md import commands

REPO = Path(__file__).resolve().parents[2]
SMALL = ["--n-small", "30", "--n-big", "6", "--size-ratio", "2", "--W", "20", "--H", "20",
         "--seed", "1", "--sample-interval", "0.5"]


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "granular_clock", *args]


def test_a_cold_cache_is_announced_before_compiling(tmp_path):
    """An empty NUMBA_CACHE_DIR: the first stderr line is the notice (the run is
    stopped there, compiling is not waited for)."""
    from granular_clock.md import warmup

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cold")}
    check = subprocess.run(_cli("warmup", "--check"), env=env, capture_output=True,
                           text=True, timeout=120)
    assert check.returncode == 1 and "cold" in check.stdout, check
    proc = subprocess.Popen(_cli("simulate", *SMALL, "--collisions", "100", "--out",
                                 str(tmp_path / "run.h5")),
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = proc.stderr.readline()
    finally:
        proc.kill()
        proc.communicate(timeout=60)
    assert first.strip() == warmup.NOTICE


@pytest.mark.slow
def test_warmup_fills_the_cache_that_a_run_then_uses(tmp_path):
    env = dict(os.environ)
    cache = env.setdefault("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    done = subprocess.run(_cli("warmup"), env=env, capture_output=True, text=True,
                          timeout=1200)
    assert done.returncode == 0, done.stderr
    check = subprocess.run(_cli("warmup", "--check"), env=env, capture_output=True,
                           text=True, timeout=120)
    assert check.returncode == 0 and "warm" in check.stdout, check
    assert Path(cache) in Path(check.stdout.split(": ", 1)[1].strip()).parents
    run = subprocess.run(_cli("simulate", *SMALL, "--collisions", "100", "--out",
                              str(tmp_path / "run.h5")),
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "compiling" not in run.stderr


def test_the_command_line_defaults_to_the_makefiles_cache_folder():
    """With NUMBA_CACHE_DIR unset, ``granular-clock`` (in a virtual environment)
    sets it for its own process to ``<venv>/numba-cache/<hash of the sources>``:
    the Makefile's ``NUMBA_CACHE_DIR`` when the venv is the checkout's ``.venv``.
    (Nothing is compiled or written: numba is not imported.)"""
    from granular_clock.md import warmup

    if sys.prefix == sys.base_prefix or not os.access(sys.prefix, os.W_OK):
        pytest.skip("not in a writable virtual environment")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    code = ("import os, sys; from granular_clock.cli import _process_defaults; "
            "_process_defaults(); print(os.environ.get('NUMBA_CACHE_DIR')); "
            "print('numba' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    folder, numba_loaded = proc.stdout.split()
    assert Path(folder) == Path(sys.prefix) / "numba-cache" / warmup.source_hash()
    assert numba_loaded == "False"
    if shutil.which("make") is None:
        pytest.skip("no make")
    make = subprocess.run(
        ["make", "--no-print-directory", "-s", "--eval",
         "print-numba-cache: ; @echo $(NUMBA_CACHE_DIR)", "print-numba-cache"],
        cwd=REPO, capture_output=True, text=True, timeout=60)
    assert make.returncode == 0, make.stderr
    made = Path(make.stdout.strip())
    assert made.name == warmup.source_hash()
    assert made.parent == REPO / ".venv" / "numba-cache"


def test_main_applies_the_process_defaults_to_a_command_only(monkeypatch, capsys):
    """``main()`` run as the program (no argv) sets them before a command; with
    argv (a library caller) or for --version it leaves the process alone."""
    from granular_clock import cli

    calls = []
    monkeypatch.setattr(cli, "_process_defaults", lambda: calls.append(1))
    monkeypatch.setattr(sys, "argv", ["granular-clock", "info", "/nonexistent/run.h5"])
    assert cli.main() == 2
    assert calls == [1]
    assert cli.main(["info", "/nonexistent/run.h5"]) == 2
    monkeypatch.setattr(sys, "argv", ["granular-clock", "--version"])
    with pytest.raises(SystemExit):
        cli.main()
    assert calls == [1]
    capsys.readouterr()


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _log_lines(monkeypatch, caplog, config, calls):
    """LogProgress fed ``(wall, t, collisions)`` calls on a fake clock."""
    clock = _Clock()
    monkeypatch.setattr(commands.time, "perf_counter", clock)
    progress = commands.LogProgress(config, interval=10.0)
    with caplog.at_level(logging.INFO, logger="granular_clock.progress"):
        for wall, t, collisions in calls:
            clock.now = wall
            progress(t, collisions)
    return [r.getMessage() for r in caplog.records if r.name == "granular_clock.progress"]


def test_the_log_rate_and_eta_leave_out_the_compilation(monkeypatch, caplog):
    """The first call ends after 60 s of compilation; then 1000 collisions a second."""
    config = SimulationConfig(duration=100.0)
    lines = _log_lines(monkeypatch, caplog, config,
                       [(60.0, 1.0, 500), (70.0, 11.0, 10_500), (80.0, 21.0, 20_500)])
    assert lines, "no log line"
    assert "1000 collisions/s" in lines[0], lines
    assert "ETA 0:01:29" in lines[0], lines  # 89 time units at 1 per second


def test_a_run_bounded_by_collisions_logs_its_collision_goal(monkeypatch, caplog):
    config = SimulationConfig(duration=None, collisions=50_000)
    lines = _log_lines(monkeypatch, caplog, config,
                       [(1.0, 0.1, 100), (12.0, 5.0, 10_100)])
    assert lines, "no log line"
    assert "/ -" not in lines[0], lines
    assert "10,100 / 50,000 collisions" in lines[0], lines


def test_a_run_over_before_its_first_line_logs_one_when_it_ends(monkeypatch, caplog):
    """A batch run shorter than the log interval after its first call (a warm cache,
    a small system) logged nothing at all: it logs its one line at the end."""
    clock = _Clock()
    monkeypatch.setattr(commands.time, "perf_counter", clock)
    progress = commands.LogProgress(SimulationConfig(duration=100.0), interval=10.0)
    with caplog.at_level(logging.INFO, logger="granular_clock.progress"):
        for wall, t, collisions in [(1.0, 0.1, 100), (1.5, 50.0, 600)]:
            clock.now = wall
            progress(t, collisions)
        clock.now = 2.0
        progress.close()
    lines = [r.getMessage() for r in caplog.records if r.name == "granular_clock.progress"]
    assert len(lines) == 1, lines
    assert lines[0].startswith("t = 50 / 100, 600 collisions, 500 collisions/s"), lines
