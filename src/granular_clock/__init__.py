"""granular_clock: simulate, analyse and explain the granular clock.

The package follows Lambiotte, Salazar & Brenig, *From particle segregation to the
granular clock*: an event-driven simulation of a binary mixture of inelastic hard
discs (``granular_clock.md``), the four-variable empirical model
([`granular_clock.model`][granular_clock.model]), signal analysis
([`granular_clock.analysis`][granular_clock.analysis]), files (``granular_clock.io``) and figures
([`granular_clock.plots`][granular_clock.plots]).

The names most work needs are here::

    from granular_clock import SimulationConfig, simulate, open_run, analyze
    result = simulate(SimulationConfig(gamma=0.58, duration=2000.0), out="run.h5")
    analyze(open_run("run.h5"))["regime"]

and a run with an observable of one's own and an action every 50 time units
(``Run``, ``Observable`` and ``Periodic`` are here too)::

    from granular_clock import Observable, Periodic, Run
    from granular_clock.md.operations import Action
    run = Run(SimulationConfig(duration=200.0), out="run.h5")
    run.add_observable(Observable("kinetic_energy",
                                  lambda sim, observed: sim.energy()["kinetic"],
                                  units="m g sigma1"))
    run.add(Action(lambda run: print(run.sim.time), Periodic(50.0)))
    run.run().to_xarray()["kinetic_energy"]

Importing the package is cheap and changes nothing in the process: each name
below is imported from its module on first use (so ``import granular_clock``
does not load numba, xarray or matplotlib), and no environment variable is
set.  (numba's own cache is left to numba: ``docs/install.md`` says why
and how the Makefile keeps it fresh.)

Units throughout: lengths in small-disc diameters ``sigma1``, masses in ``m``,
gravity ``g = 1``, so times are in ``sqrt(sigma1 / g)`` and energies in
``m g sigma1`` ([`granular_clock.units`][granular_clock.units] is a ``pint`` registry of them).
"""

import importlib as _importlib
import typing as _typing

from granular_clock._version import __version__

#: Public name -> module that defines it.
_EXPORTS: dict[str, str] = {
    # configuration
    "SimulationConfig": "granular_clock.config",
    "Species": "granular_clock.config",
    "Partition": "granular_clock.config",
    # the event-driven simulation
    "Simulation": "granular_clock.md.simulation",
    "simulate": "granular_clock.md.run",
    "RunResult": "granular_clock.md.run",
    "RunInterrupted": "granular_clock.md.run",
    "Run": "granular_clock.md.run",
    "Observable": "granular_clock.md.operations",
    "Periodic": "granular_clock.md.triggers",
    # files
    "open_run": "granular_clock.io.runfile",
    "read_run": "granular_clock.io.runfile",
    "RunData": "granular_clock.io.runfile",
    "open_timeseries": "granular_clock.io.runfile",
    "write_xyz": "granular_clock.io.xyz",
    "write_gsd": "granular_clock.io.gsdfile",
    # analysis
    "analyze": "granular_clock.analysis.runs",
    "analyze_signal": "granular_clock.analysis.summary",
    # the empirical model
    "ModelParams": "granular_clock.model.equations",
    "simulate_model": "granular_clock.model.integrate",
    # notebooks
    "ProgressBar": "granular_clock.progress",
    # errors
    "UserInputError": "granular_clock.errors",
    "FileFormatError": "granular_clock.errors",
}

_SUBMODULES = ("analysis", "config", "errors", "io", "md", "model", "plots", "units")

__all__ = [
    "__version__",
    "FileFormatError",
    "ModelParams",
    "Partition",
    "Observable",
    "Periodic",
    "ProgressBar",
    "Run",
    "RunData",
    "RunInterrupted",
    "RunResult",
    "Simulation",
    "SimulationConfig",
    "Species",
    "UserInputError",
    "analyze",
    "analyze_signal",
    "open_run",
    "open_timeseries",
    "read_run",
    "simulate",
    "simulate_model",
    "write_gsd",
    "write_xyz",
    "analysis",
    "config",
    "errors",
    "io",
    "md",
    "model",
    "plots",
    "units",
]

if _typing.TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from granular_clock import analysis, config, errors, io, md, model, plots, units
    from granular_clock.analysis.runs import analyze
    from granular_clock.analysis.summary import analyze_signal
    from granular_clock.config import Partition, SimulationConfig, Species
    from granular_clock.errors import FileFormatError, UserInputError
    from granular_clock.io.gsdfile import write_gsd
    from granular_clock.io.runfile import RunData, open_timeseries, read_run
    from granular_clock.io.runfile import read_run as open_run
    from granular_clock.io.xyz import write_xyz
    from granular_clock.md.operations import Observable
    from granular_clock.md.run import Run, RunInterrupted, RunResult, simulate
    from granular_clock.md.simulation import Simulation
    from granular_clock.md.triggers import Periodic
    from granular_clock.model.equations import ModelParams
    from granular_clock.model.integrate import simulate_model
    from granular_clock.progress import ProgressBar


def __getattr__(name: str) -> object:
    """Import a public name from its module on first use (PEP 562)."""
    if name in _EXPORTS:
        module = _importlib.import_module(_EXPORTS[name])
        value = getattr(module, "read_run" if name == "open_run" else name)
    elif name in _SUBMODULES:
        value = _importlib.import_module(f"granular_clock.{name}")
    else:
        raise AttributeError(f"module 'granular_clock' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(__all__) | {"__version__"})
