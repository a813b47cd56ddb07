"""``granular-clock live``/``view`` as child processes, for the live view's tests."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path


def default_signals() -> None:
    # the child starts as from a shell: an ignored SIGINT or SIGTERM in the test
    # process (ignored signals survive exec) would make Ctrl-C and terminate() no-ops
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def stderr_of(tmp_path: Path) -> str:
    return (tmp_path / "stderr.txt").read_text()


def start(tmp_path: Path, *args: str, new_session: bool = False
          ) -> tuple[subprocess.Popen, str]:
    """``granular-clock ARGS`` in ``tmp_path``; the child and the page address it
    printed.  ``new_session``: in a process group of its own (Ctrl-C at a terminal
    goes to the whole group)."""
    # stderr to a file, not a pipe: a pipe nobody reads blocks the child once full
    err = open(tmp_path / "stderr.txt", "w")  # noqa: SIM115 - the child holds it
    proc = subprocess.Popen([sys.executable, "-m", "granular_clock.cli", *args],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=err, text=True,
                            preexec_fn=default_signals, start_new_session=new_session)
    err.close()
    line = proc.stdout.readline()
    if "http://" not in line:
        proc.kill()
        raise AssertionError(f"no address printed: {line!r} {stderr_of(tmp_path)}")
    return proc, line.split()[2]
