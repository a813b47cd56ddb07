"""Atomic replacement of a file: write a temporary sibling, fsync, rename.

A reader (or a crash at any instant, including ``SIGKILL``) sees either the old
complete file or the new complete file, never a half-written one: the new
content goes to ``.<name>.tmp-<pid>`` in the same folder (same file system, so
the rename is atomic), is flushed to disk with ``fsync``, and only then replaces
the target with ``os.replace``. The folder is fsynced too, so the rename itself survives a power
cut.

A ``SIGKILL`` while the temporary file is being written leaves that temporary
file behind (nothing can clean up after ``SIGKILL``); the target is untouched.
The next writer of the same target removes it (`remove_stale_temporaries`:
the temporary files of that target whose process is gone).

Kept rather than taken from a dependency: neither h5py nor the standard library
offers an atomic replace with the folder fsync, and the small packages that did
(``atomicwrites``) are unmaintained; these few lines are the whole idiom.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


def temporary_path(path: str | Path) -> Path:
    """Name of the temporary sibling used to write ``path``: ``.<name>.tmp-<pid>``."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine (one of another user's too)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # PermissionError: it exists, and is not ours
        return True
    return True


def remove_stale_temporaries(path: str | Path) -> list[Path]:
    """Remove the temporary siblings of ``path`` (``.<name>.tmp-<pid>``) whose
    writing process is gone (killed during its write); returns them.  Those of a
    live process (another writer) and this process's own are left alone."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    prefix = f".{path.name}.tmp-"
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        pid = entry.name[len(prefix):]
        if not pid.isdigit() or int(pid) == os.getpid() or _alive(int(pid)):
            continue
        with contextlib.suppress(OSError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


def fsync_path(path: str | Path) -> None:
    """Flush a file's (or a folder's) content and metadata to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_write(path: str | Path) -> Iterator[Path]:
    """Context manager yielding a temporary path that replaces ``path`` on success.

    Write the new content to the yielded path and close it inside the ``with``
    block.  On normal exit the temporary file is fsynced and renamed onto
    ``path``; if the block raises, the temporary file is removed and ``path`` is
    left exactly as it was.

    Parameters
    ----------
    path : str or Path
        Final destination.  Its folder must exist.

    Yields
    ------
    Path
        The temporary file to write, in the same folder as ``path``.
    """
    path = Path(path)
    remove_stale_temporaries(path)
    tmp = temporary_path(path)
    try:
        yield tmp
        fsync_path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    # Make the rename durable; some file systems refuse to fsync a folder.
    with contextlib.suppress(OSError):
        fsync_path(path.parent if str(path.parent) else Path("."))
