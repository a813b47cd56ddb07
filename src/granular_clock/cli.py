"""The ``granular-clock`` command.

Each concern registers its own sub-commands from a ``commands`` module
(``granular_clock.md.commands``, ``granular_clock.model.commands``, ...), each with
a ``register(subparsers)`` function; the handlers call the same public functions a
notebook would.  Heavy imports happen inside handlers so that ``--help`` is fast.

Bad input (:class:`~granular_clock.errors.UserInputError`) becomes one line on
stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import sys
from collections.abc import Sequence
from typing import NoReturn

from granular_clock import __version__
from granular_clock.errors import UserInputError

#: Modules that contribute sub-commands, in the order they appear in ``--help``.
COMMAND_MODULES = (
    "granular_clock.md.commands",
    "granular_clock.analysis.commands",
    "granular_clock.model.commands",
    "granular_clock.plots.commands",
    "granular_clock.io.commands",
    "granular_clock.analysis.sweep_cli",
    "granular_clock.analysis.flux_cli",
    "granular_clock.live.commands",
)


class OneLineParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line (``granular-clock
    simulate: error: ...``) and a hint to ``--help``, with exit status 2, instead of
    the whole usage before the line that matters; ``--help`` still prints it.  Its
    sub-command parsers are of the same class (argparse's default)."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text}\n(see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="granular-clock",
        description="Simulate, analyse and explain the granular clock.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # that concern has no commands yet
                continue
            raise
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``granular-clock``; returns the exit status.

    Ctrl-C anywhere before the run loop takes over (loading the commands, parsing
    the flags, compiling) is one line and exit status 130; a machine out of memory
    (e.g. a box or a disc count far beyond what it holds) is one line and exit
    status 2.
    """
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        # the command line as run, recorded in the history of the files it writes
        words = list(sys.argv[1:] if argv is None else argv)
        args.command_line = shlex.join(["granular-clock", *words])
        status = args.handler(args)
    except UserInputError as exc:
        text = " ".join(str(exc).split("\n"))
        print(f"granular-clock: error: {text}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("granular-clock: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print("granular-clock: error: out of memory: this machine cannot hold the run as "
              "configured (fewer discs, a smaller box or fewer species)", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (`granular-clock info run.h5 | head`): stop quietly,
        # as a command killed by SIGPIPE would
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + 13
    return int(status or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
