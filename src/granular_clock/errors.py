"""Exceptions that the command line turns into one clear line and exit status 2."""

from __future__ import annotations


class UserInputError(ValueError):
    """Bad input from the user: a parameter out of range, a bad file, an unknown key.

    The message names the parameter, the value given and what is allowed, e.g.
    ``alpha must be in (0, 1], got 1.3``.
    """


class FileFormatError(UserInputError):
    """A file that is missing, corrupt, or not one of ours."""


class OutputError(UserInputError):
    """An output that cannot be written (a full disk, a file system gone read-only):
    one clear line and exit status 2; what was written before is kept."""


class DamagedFileError(FileFormatError):
    """A run file of ours whose stored configuration, species or layout do not match
    their checksum: refused by every reader, and never taken for a torn first write
    that a sweep may start again."""
