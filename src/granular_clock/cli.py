"""The ``granular-clock`` command.

Each concern registers its own sub-commands from a ``commands`` module
(``granular_clock.md.commands``, ``granular_clock.model.commands``, ...), each with
a ``register(subparsers)`` function; the handlers call the same public functions a
notebook would.  Heavy imports happen inside handlers so that ``--help`` is fast.

Bad input ([`UserInputError`][granular_clock.errors.UserInputError]) becomes one line on stderr and
exit status 2, never a traceback.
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

#: Sub-command -> (module that registers it, its one-line help), in the order of
#: ``--help``.  ``--help`` and ``--version`` list them from this table alone, and a
#: command imports only its own module, so that neither loads numpy (or numba,
#: xarray, matplotlib...); ``tests/test_cli_startup.py`` checks that the table says
#: what the modules register.
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": ("granular_clock.md.commands", "run the event-driven simulation"),
    "warmup": ("granular_clock.md.warmup",
               "compile the engine's kernels into numba's cache (first run only, about a "
               "minute)"),
    "analyze": ("granular_clock.analysis.commands",
                "regime, amplitudes, period, phase lag of a run file"),
    "model": ("granular_clock.model.commands", "the four-variable empirical model"),
    "animate": ("granular_clock.plots.commands",
                "animate the snapshots of a run file (GIF, or MP4 with ffmpeg)"),
    "reproduce": ("granular_clock.plots.commands",
                  "run everything the paper's figures need and write them (PNG + data)"),
    "info": ("granular_clock.io.commands", "describe a run file"),
    "export": ("granular_clock.io.commands",
               "export a run's snapshots (extended XYZ for ASE/OVITO, GSD for freud/OVITO)"),
    "sweep": ("granular_clock.analysis.sweep_cli",
              "parameter sweep: one run per value, in parallel, tabulated"),
    "fluxes": ("granular_clock.analysis.flux_cli",
               "escape rates per disc from the crossing record; the model fitted to them"),
    "live": ("granular_clock.live.commands", "run the simulation and watch it in the browser"),
    "view": ("granular_clock.live.commands", "replay a run file in the browser"),
}

#: Modules that contribute sub-commands, in the order they appear in ``--help``.
COMMAND_MODULES = tuple(dict.fromkeys(module for module, _ in COMMANDS.values()))


class OneLineParser(argparse.ArgumentParser):
    """An `argparse.ArgumentParser` whose errors are one line (``granular-clock
    simulate: error: ...``) and a hint to ``--help``, with exit status 2, instead of
    the whole usage before the line that matters; ``--help`` still prints it.  Its
    sub-command parsers are of the same class (argparse's default)."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text}\n(see '{self.prog} --help')\n")


def _command_word(argv: Sequence[str]) -> str | None:
    """The sub-command named in ``argv`` (the top level has only flags without values)."""
    return next((word for word in argv if not word.startswith("-")), None)


def build_parser(command: str | None = None, *, lazy: bool = False) -> argparse.ArgumentParser:
    """The parser of ``granular-clock``.

    By default every command module is imported and registers its commands. With ``lazy=True`` only
    the module of ``command`` is (none when ``command`` is ``None`` or unknown); the other commands
    are names with their help line, enough for ``--help``, ``--version`` and the error of an unknown
    command.
    """
    parser = OneLineParser(
        prog="granular-clock",
        description="Simulate, analyse and explain the granular clock.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    wanted = COMMANDS[command][0] if command in COMMANDS else None
    for name, (module_name, help_text) in COMMANDS.items():
        if name in subparsers.choices:
            continue  # registered with its module
        if lazy and module_name != wanted:
            subparsers.add_parser(name, help=help_text, add_help=False)
            continue
        importlib.import_module(module_name).register(subparsers)
    return parser


def _process_defaults() -> None:
    """Defaults of the ``granular-clock`` process (not of a library user's, who
    calls [`main`][granular_clock.cli.main] with ``argv``): numba's cache folder, the one the
    Makefile and ``granular-clock warmup`` use
    ([`granular_clock.md.warmup.set_default_cache_dir`][granular_clock.md.warmup.set_default_cache_dir]),
    and matplotlib's non-interactive backend for the figures the commands save
    (``MPLBACKEND``, unless set).  The library never calls ``matplotlib.use``."""
    from granular_clock.md.warmup import set_default_cache_dir

    set_default_cache_dir()
    if "matplotlib" not in sys.modules:
        os.environ.setdefault("MPLBACKEND", "agg")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``granular-clock``; returns the exit status.

    Ctrl-C anywhere before the run loop takes over (loading the commands, parsing
    the flags, compiling) is one line and exit status 130; a machine out of memory
    (e.g. a box or a disc count far beyond what it holds) is one line and exit
    status 2.
    """
    try:
        words = list(sys.argv[1:] if argv is None else argv)
        command = _command_word(words)
        if argv is None and command in COMMANDS:  # a command run as the program
            _process_defaults()
        parser = build_parser(command, lazy=True)
        args = parser.parse_args(words)
        # the command line as run, recorded in the history of the files it writes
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
