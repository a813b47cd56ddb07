"""Checks on an output path made before any work starts, and the run-file lock.

Every command that writes a file calls [`check_output`][granular_clock.io.preflight.check_output]
first, so that a problem with the output (a missing or read-only folder, a name too long for the
file system, a file that would be overwritten) is one clear line and exit status 2 before the first
collision, never a traceback at the first checkpoint.

[`OutputLock`][granular_clock.io.preflight.OutputLock] is the lock a writer holds on a run file for
its whole life: a second process writing the same file is refused (see ``docs/files.md``).
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path
from typing import Any

from granular_clock.errors import UserInputError

#: The longest suffix
#: [`granular_clock.io.atomic.temporary_path`][granular_clock.io.atomic.temporary_path] adds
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

    Returns
    -------
    Path

    Raises
    ------
    UserInputError
        Naming the flag, the path and the problem: the folder is missing, not a
        folder or not writable; the name (with the temporary name of the atomic
        write) is too long for the file system; the file exists and
        ``overwrite`` is false; the extension is not one of ``suffixes``.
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
    elif must_exist:
        raise UserInputError(f"{flag} {text!r} does not exist: nothing to resume")
    _check_writable(folder, flag, text)
    return path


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
    """[`check_output`][granular_clock.io.preflight.check_output] for a figure: an image extension
    matplotlib writes."""
    return check_output(path, flag=flag, overwrite=overwrite, suffixes=PLOT_SUFFIXES)


def lock_path(path: str | Path) -> Path:
    """The lock file of a run file: ``.<name>.lock`` in the same folder."""
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


class OutputLock:
    """An exclusive lock on a run file, held while a process writes it.

    The lock is the ``filelock`` lock (``flock`` on Unix, ``msvcrt.locking`` on Windows) of the
    sibling ``.<name>.lock`` (the run file itself is replaced at every checkpoint, so it cannot
    carry the lock). The lock file holds the writer's process id and is removed on release; a writer
    killed with ``SIGKILL`` leaves it behind, unlocked (the system drops the lock), and the next
    writer takes it over.

    Raises
    ------
    UserInputError
        On entry, if another process holds the lock.
    """

    def __init__(self, path: str | Path, *, flag: str = "--out") -> None:
        self.path = Path(path)
        self.lock = lock_path(self.path)
        self.flag = flag
        self._held: Any = None
        self._inode: int | None = None
        self._soft = False

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def _acquired(self, fd: int) -> None:
        """filelock's ``on_acquired``: the lock's file descriptor, just locked."""
        self._inode = os.fstat(fd).st_ino
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, f"{os.getpid()}\n".encode())

    def acquire(self) -> None:
        import filelock

        while True:
            options: dict[str, Any] = {"blocking": False, "is_singleton": False,
                                       "thread_local": False, "mode": 0o644}
            try:
                held = filelock.FileLock(self.lock, on_acquired=self._acquired, **options)
            except ValueError:  # a soft lock (no flock nor msvcrt): filelock's own marker
                self._soft = True
                held = filelock.FileLock(self.lock, **options)
            try:
                held.acquire()
            except filelock.Timeout:
                try:  # the pid: the file's first word (filelock's soft marker says more)
                    words = self.lock.read_bytes()[:64].decode(errors="replace").split()
                except OSError:
                    words = []
                holder = words[0] if words else ""
                raise UserInputError(
                    f"{self.flag} {str(self.path)!r} is being written by another process "
                    f"(pid {holder or '?'}); wait for it to end or choose another file"
                ) from None
            if self._soft:  # the file is the lock: it exists, it is ours
                break
            # the holder before us may have removed the file between our open and
            # our lock: then we hold a lock nobody else sees; start again
            try:
                same = os.stat(self.lock).st_ino == self._inode
            except FileNotFoundError:
                same = False
            if same:
                break
            held.release()
        self._held = held

    def release(self) -> None:
        if self._held is None:
            return
        if not self._soft:
            # removed while still locked, so that a waiter which opened it sees it gone
            with contextlib.suppress(OSError):
                os.unlink(self.lock)
        self._held.release()
        self._held = None
