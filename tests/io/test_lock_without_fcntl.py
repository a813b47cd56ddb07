"""The run-file lock works where there is no ``fcntl`` (Windows): OutputLock is
filelock's lock, and io/preflight.py does not import ``fcntl`` itself."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import sys, tempfile, warnings
from pathlib import Path
sys.modules["fcntl"] = None  # as on Windows: import fcntl fails
warnings.simplefilter("ignore")  # filelock's note that only its soft lock is left
from granular_clock.errors import UserInputError
from granular_clock.io.preflight import OutputLock
folder = Path(tempfile.mkdtemp())
lock_file = folder / ".run.h5.lock"
with OutputLock(folder / "run.h5"):
    assert lock_file.exists()
    try:
        OutputLock(folder / "run.h5").acquire()
    except UserInputError as exc:
        print(exc)
    else:
        print("a second writer was not refused")
print("lock file left" if lock_file.exists() else "released")
with OutputLock(folder / "run.h5"):  # and it can be taken again
    pass
"""


def test_output_lock_without_fcntl():
    proc = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "is being written by another process (pid " in lines[0], lines
    assert lines[1] == "released"
