"""Checks on an output path made before any work starts, and the run-file lock.

Every command that writes a file calls [`check_output`][granular_clock.io.preflight.check_output]
first, so that a problem with the output (a missing or read-only folder, a name too long for the
file system, a file that would be overwritten) is one clear line and exit status 2 before the first
collision, never a traceback at the first checkpoint.

[`OutputLock`][granular_clock.io.preflight.OutputLock] is the lock a writer holds on a run file for
its whole life: a second process writing the same file is refused (see ``docs/files.md``).

[`size_warning`][granular_clock.io.preflight.size_warning] is the one line a run projected above a
few GB (or above `WARN_ROWS` rows) prints before it
starts, and then goes on.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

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


#: A run file projected above this many bytes (a few GB) is announced by one
#: warning line before the run starts; the run goes on (the size may be meant).
WARN_BYTES = 2 * 10**9
#: Likewise for more rows than this of samples or of snapshots.
WARN_ROWS = 10**8
#: Bytes per disc of the two checkpoint slots (fdisc, idisc, the final state and
#: the event tree), an upper estimate.
CHECKPOINT_DISC_BYTES = 2 * (11 * 8 + 12 * 8 + 4 * 8 + 4 * 16)


@dataclass(frozen=True)
class ProjectedSize:
    """What `projected_size` returns (rows and bytes of a planned run)."""

    samples: int | None
    snapshots: int | None
    sample_bytes: int
    snapshot_bytes: int
    checkpoint_bytes: int
    bytes: int


def projected_size(config) -> ProjectedSize:
    """The size a run of ``config`` is projected to write, before it starts.

    Returns a `ProjectedSize`: ``samples`` and ``snapshots`` (rows up to
    ``duration``; ``None`` for a run limited by ``collisions`` only, whose end
    time is not known in advance),
    ``sample_bytes`` and ``snapshot_bytes`` (their rows' bytes),
    ``checkpoint_bytes`` (the two slots of the engine state, with its cell lists:
    one level of cells per species, see ``md/cells.py``) and ``bytes``, the sum of
    what is known.  Crossing records are not counted.
    """
    from granular_clock.md.cells import build_levels
    from granular_clock.md.operations import builtin_observables
    from granular_clock.md.simulation import EVENT_KINDS

    n_species = len(config.species)
    sizes = {"species": n_species, "side": 2, "compartment": config.n_compartments,
             "kind": len(EVENT_KINDS)}
    row = 0
    for o in builtin_observables(config.n_compartments):
        count = 1
        for dim in o.dims:
            count *= sizes[dim]
        row += count * np.dtype(o.dtype).itemsize
    diameters = sorted({s.diameter for s in config.species})
    levels = build_levels(config.W, config.H, np.array(diameters),
                          cell_size=config.base_cell_size)
    level_nx = np.asarray(levels["level_nx"])
    level_ny = np.asarray(levels["level_ny"])
    cells_of = {d: int(level_nx[k]) * int(level_ny[k]) for k, d in enumerate(diameters)}
    cells = sum(cells_of[s.diameter] for s in config.species)
    checkpoint = config.n_discs * CHECKPOINT_DISC_BYTES + 2 * 8 * cells
    frame = 4 * 8 * config.n_discs + 8
    samples = snapshots = None
    total = checkpoint
    if config.duration is not None:
        samples = int(config.duration // config.sample_interval) + 1
        total += samples * row
        if config.snapshot_interval is not None:
            snapshots = int(config.duration // config.snapshot_interval) + 1
            total += snapshots * frame
    return ProjectedSize(samples=samples, snapshots=snapshots, sample_bytes=row,
                         snapshot_bytes=frame, checkpoint_bytes=checkpoint, bytes=total)


def size_text(n: float) -> str:
    """``n`` bytes in decimal units (``1.8 GB``)."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB", "EB"):
        if n < 1000 or unit == "EB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return ""  # pragma: no cover


def size_warning(config) -> str | None:
    """One line announcing a run projected above `WARN_BYTES` or
    `WARN_ROWS` rows of samples or snapshots (``None`` otherwise)."""
    p = projected_size(config)
    samples, snapshots = p.samples, p.snapshots
    big_rows = [(rows, what) for rows, what in ((samples, "samples"), (snapshots, "snapshots"))
                if rows is not None and rows > WARN_ROWS]
    if p.bytes <= WARN_BYTES and not big_rows:
        return None
    parts = []
    if samples is not None:
        parts.append(f"{samples:,} samples of {size_text(p.sample_bytes)} "
                     f"(sample_interval = {config.sample_interval:g})")
    if snapshots is not None:
        parts.append(f"{snapshots:,} snapshots of {config.n_discs:,} discs "
                     f"(snapshot_interval = {config.snapshot_interval:g})")
    parts.append(f"a checkpoint of {size_text(p.checkpoint_bytes)}")
    return (f"the run file is projected to reach {size_text(p.bytes)}: "
            + ", ".join(parts) + "; going on (stop it with Ctrl-C)")
