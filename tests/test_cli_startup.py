"""The command line starts fast: ``--help`` and ``--version`` list the commands from
``granular_clock.cli.COMMANDS`` without importing any command module (so neither
numpy, numba, xarray nor matplotlib), and a command imports its own module only.
(The wall time is measured by ``benchmarks/cli_startup.py``, not here.)"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from granular_clock import cli

HEAVY = ("numpy", "numba", "xarray", "matplotlib", "h5py", "scipy", "pandas")


def _modules_after(argv: list[str]) -> dict:
    """Run ``main(argv)`` in a fresh interpreter; the modules loaded and its output."""
    code = (
        "import sys, json, io, contextlib; from granular_clock.cli import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        "    try:\n"
        f"        status = main({argv!r})\n"
        "    except SystemExit as exc:\n"
        "        status = exc.code\n"
        "print(json.dumps({'status': status, 'out': out.getvalue(), "
        "'modules': sorted(sys.modules)}))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    return json.loads(proc.stdout)


@pytest.mark.parametrize("argv", [["--help"], ["--version"]])
def test_help_and_version_import_no_command_module(argv):
    seen = _modules_after(argv)
    assert seen["status"] == 0
    loaded = set(seen["modules"])
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    assert not [m for m in loaded if m in cli.COMMAND_MODULES]
    if argv == ["--help"]:
        for name in cli.COMMANDS:
            assert name in seen["out"]


def test_a_command_imports_its_own_module_only():
    seen = _modules_after(["info", "--help"])
    assert seen["status"] == 0 and "granular-clock info" in seen["out"]
    loaded = [m for m in seen["modules"] if m in cli.COMMAND_MODULES]
    assert loaded == ["granular_clock.io.commands"]


def test_the_table_says_what_the_modules_register():
    """Names, order and help lines of the lazy parser are those of the full one."""
    full, lazy = cli.build_parser(), cli.build_parser(lazy=True)
    assert lazy.format_help() == full.format_help()
    sub = next(a for a in full._actions if a.dest == "command")
    registered = {a.dest: a.help for a in sub._choices_actions}
    assert registered == {name: help for name, (_, help) in cli.COMMANDS.items()}
    assert list(registered) == list(cli.COMMANDS)
    for name, (module, _) in cli.COMMANDS.items():
        handler = sub.choices[name].get_default("handler")
        if handler is not None:  # (``model`` has sub-commands of its own)
            assert handler.__module__ == module, name


@pytest.mark.parametrize("argv", [["--version"], ["info", "--help"]])
def test_python_dash_m_granular_clock(argv):
    proc = subprocess.run([sys.executable, "-m", "granular_clock", *argv],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    if argv == ["--version"]:
        from granular_clock import __version__

        assert proc.stdout.strip() == f"granular-clock {__version__}"
    else:
        assert proc.stdout.startswith("usage: granular-clock info")
