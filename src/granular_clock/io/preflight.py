"""Checks on an output path made before any work starts, and the run-file lock.

Every command that writes a file calls :func:`check_output` first, so that a
problem with the output (a missing or read-only folder, a name too long for the
file system, a file that would be overwritten) is one clear line and exit
status 2 before the first collision, never a traceback at the first checkpoint.

:class:`OutputLock` is the lock a writer holds on a run file for its whole life:
a second process writing the same file is refused (see ``docs/files.md``).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import tempfile
from pathlib import Path

from granular_clock.errors import UserInputError

#: The longest suffix :func:`granular_clock.io.atomic.temporary_path` adds
#: (``.tmp-`` and a process id of up to 7 digits, Linux's largest ``pid_max``
#: being 4,194,304) and the dot it puts in front; the lock file's ``.lock`` is shorter.
TEMPORARY_OVERHEAD = len(".") + len(".tmp-") + 7

#: Image formats ``--plot`` accepts (matplotlib's raster and vector writers).
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".svgz", ".eps", ".ps", ".jpg", ".jpeg", ".tif",
                 ".tiff", ".webp")


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def check_output(
    path: str | Path,
    *,
    flag: str = "--out",
    overwrite: bool = False,
    suffixes: tuple[str, ...] | None = None,
    must_exist: bool = False,
    exists_hint: str = "replace it with --overwrite or choose another name",
    in_place: bool = False,
) -> Path:
    """Check that ``path`` can be written, before anything is computed.

    Parameters
    ----------
    path : str or Path
        The file to write.  A name ending in ``/`` (or an existing folder) is
        refused: it names a folder, not a file.
    flag : str
        The option that gave the path, named in the error messages.
    overwrite : bool
        Whether an existing file may be replaced (``--overwrite``).
    suffixes : tuple of str, optional
        Allowed file-name extensions (lower case, with the dot).
    must_exist : bool
        The file is to be continued (``--resume``): it must exist.
    exists_hint : str
        What the error for an existing file suggests.
    in_place : bool
        The file is continued in place (``--resume`` without another ``--out``),
        which replaces it: a read-only file (no write permission bit, or not
        writable by this user) is refused unless ``overwrite``.

    Returns
    -------
    Path

    Raises
    ------
    UserInputError
        Naming the flag, the path and the problem: the folder is missing, not a
        folder or not writable; the name (with the temporary name of the atomic
        write) is too long for the file system; the file exists and
        ``overwrite`` is false; the extension is not one of ``suffixes``; a file
        continued ``in_place`` is read-only and ``overwrite`` is false.
    """
    text = os.fspath(path)
    if not text:
        raise UserInputError(f"{flag}: the file name is empty")
    path = Path(text)
    if text.endswith(os.sep) or path.is_dir():
        raise UserInputError(
            f"{flag} {text!r} names a folder, not a file; give a file name in it "
            f"(e.g. {str(path / 'run.h5')!r})"
        )
    folder = path.parent
    if not folder.exists():
        raise UserInputError(
            f"cannot write {flag} {text!r}: the folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise UserInputError(f"cannot write {flag} {text!r}: {str(folder)!r} is not a folder")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise UserInputError(
            f"{flag} {text!r}: unknown file type {path.suffix or '(none)'!r}; "
            f"allowed: {', '.join(suffixes)}"
        )
    limit = _name_max(folder)
    size = len(os.fsencode(path.name)) + TEMPORARY_OVERHEAD
    if size > limit:
        raise UserInputError(
            f"{flag} {text!r}: the file name is too long for this file system "
            f"({len(os.fsencode(path.name))} bytes; at most {limit - TEMPORARY_OVERHEAD}, "
            "leaving room for the temporary name of the atomic write)"
        )
    if path.exists() or path.is_symlink():
        if not path.is_file():
            raise UserInputError(f"{flag} {text!r} exists and is not a regular file")
        if not (overwrite or must_exist):
            raise UserInputError(f"{flag} {text!r} exists; {exists_hint}")
        if in_place and not overwrite and _read_only(path):
            raise UserInputError(
                f"{flag} {text!r} is read-only, and continuing it replaces it; make it "
                "writable, continue it into another file with --out, or replace it "
                "anyway with --overwrite")
    elif must_exist:
        raise UserInputError(f"{flag} {text!r} does not exist: nothing to resume")
    _check_writable(folder, flag, text)
    return path


def _read_only(path: Path) -> bool:
    """No write permission bit at all (``chmod 444``: which ``os.access`` does not
    see for root), or not writable by this user."""
    try:
        return not (path.stat().st_mode & 0o222) or not os.access(path, os.W_OK)
    except OSError:
        return False


def _check_writable(folder: Path, flag: str, text: str) -> None:
    """Create and remove a probe file in ``folder`` (``os.access`` misses some
    read-only mounts and access control lists)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".granular-clock-probe-", dir=folder)
    except OSError as exc:
        reason = "read-only file system" if exc.errno == errno.EROFS else (
            exc.strerror or str(exc))
        raise UserInputError(
            f"{flag} {text!r}: cannot write in the folder {str(folder)!r} ({reason})"
        ) from exc
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


def check_plot(path: str | Path, *, overwrite: bool = False, flag: str = "--plot") -> Path:
    """:func:`check_output` for a figure: an image extension matplotlib writes."""
    return check_output(path, flag=flag, overwrite=overwrite, suffixes=PLOT_SUFFIXES)


def lock_path(path: str | Path) -> Path:
    """The lock file of a run file: ``.<name>.lock`` in the same folder."""
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


class OutputLock:
    """An exclusive lock on a run file, held while a process writes it.

    The lock is an advisory ``flock`` on the sibling ``.<name>.lock`` (the run
    file itself is replaced at every checkpoint, so it cannot carry the lock).
    The lock file holds the writer's process id and is removed on release; a
    writer killed with ``SIGKILL`` leaves it behind, unlocked (the kernel drops
    the ``flock``), and the next writer takes it over.

    Raises
    ------
    UserInputError
        On entry, if another process holds the lock.
    """

    def __init__(self, path: str | Path, *, flag: str = "--out") -> None:
        self.path = Path(path)
        self.lock = lock_path(self.path)
        self.flag = flag
        self._fd: int | None = None

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def acquire(self) -> None:
        while True:
            fd = os.open(self.lock, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise UserInputError(
                    f"{self.flag} {str(self.path)!r} is being written by another process "
                    f"(pid {holder}); wait for it to end or choose another file"
                ) from None
            except OSError:
                os.close(fd)
                raise
            # the holder before us may have removed the file between our open and
            # our lock: then we hold a lock nobody else sees; start again
            try:
                same = os.stat(self.lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.lock)
        os.close(self._fd)
        self._fd = None
