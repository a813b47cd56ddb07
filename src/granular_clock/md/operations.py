"""What a run does besides the engine: operations attached to triggers.

In the manner of HOOMD-blue's writers and updaters, a
[`granular_clock.md.run.Run`][granular_clock.md.run.Run] is a
[`Simulation`][granular_clock.md.simulation.Simulation] plus a list of operations, each with a
[trigger][granular_clock.md.triggers]:

- [`Sampler`][granular_clock.md.operations.Sampler]: the time series, one row of every
  [`Observable`][granular_clock.md.operations.Observable] per firing;
- [`SnapshotWriter`][granular_clock.md.operations.SnapshotWriter]: positions and velocities of all
  discs;
- [`Checkpointer`][granular_clock.md.operations.Checkpointer]: commits the engine state and the new
  rows to the run file;
- [`Progress`][granular_clock.md.operations.Progress]: calls ``callback(time, collisions)``
  (progress bars, logs);
- [`Action`][granular_clock.md.operations.Action]: any user function ``action(run)``, which may read
  or change the simulation (a change is written into the run's history with
  [`granular_clock.md.run.Run.record_change`][granular_clock.md.run.Run.record_change]).

Observables are declared once
([`builtin_observables`][granular_clock.md.operations.builtin_observables]); the sampler, the run
file's writer and its readers iterate over the declarations, so an observable a user adds from
Python (``run.add_observable(...)``) is sampled,
written and read back like the built-in ones without touching the engine::

    run = Run(SimulationConfig(gamma=0.58, duration=200.0), out="run.h5")
    run.add_observable(Observable(
        "kinetic_energy", lambda sim, observed: sim.energy()["kinetic"],
        units="m g sigma1", description="total kinetic energy"))
    run.add(Action(lambda run: print(run.sim.time), Periodic(50.0)))
    result = run.run()
    result.timeseries["kinetic_energy"]        # [samples]

When several operations fire at the same moment they act in the order
sampler, snapshot writer, user actions, checkpointer, progress (their
``priority``), so a checkpoint holds the sample just taken.

Every checkpoint keeps each operation's `Operation.state` (its trigger's
position) and a resumed run to which the same operations are added again
restores them, so they fire as in the uninterrupted run.  A run writes only its
own `Sampler` and `SnapshotWriter` to its file: ``Run.add``
refuses one of the user's (add observables to the run's sampler instead).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from granular_clock.md.triggers import EveryCall, Periodic, Trigger, WallClock

if TYPE_CHECKING:  # pragma: no cover
    from granular_clock.md.run import Run
    from granular_clock.md.simulation import Simulation

#: The dimension names an observable's axes may take (after the sample axis).
KNOWN_DIMENSIONS = ("species", "side", "compartment", "kind")


@dataclass(frozen=True)
class Observable:
    """A quantity sampled with the time series.

    Parameters
    ----------
    name : str
        Dataset name in ``/timeseries`` and key of ``RunResult.timeseries``.
    fn : callable
        ``fn(sim, observed) -> number or array``: ``sim`` the
        [`Simulation`][granular_clock.md.simulation.Simulation] at the sample time, ``observed``
        what ``sim.observe()`` gave for this sample (computed once per sample for all observables).
    dims : tuple of str
        Names of the axes after the sample axis: ``species``, ``compartment``,
        ``side``, ``kind``, or names of the observable's own axes (their sizes
        come from ``shape``).
    shape : tuple of int
        Shape of one value, ``()`` for a number.  For known dimensions it may be
        left empty and is then taken from the run.
    dtype : numpy dtype
    units, description : str
        Written as the dataset's attributes.
    """

    name: str
    fn: Callable[[Simulation, dict[str, np.ndarray]], Any]
    dims: tuple[str, ...] = ()
    shape: tuple[int, ...] = ()
    dtype: Any = np.float64
    units: str = "1"
    description: str = ""
    #: Whether ``fn`` returns a new object at every call (the built-in observables
    #: do): then the sampler keeps it as it is instead of copying it.
    fresh: bool = False

    def __post_init__(self) -> None:
        from granular_clock.errors import UserInputError

        if not isinstance(self.name, str) or not self.name or "/" in self.name:
            raise UserInputError(f"Observable name must be a non-empty str without '/', "
                                 f"got {self.name!r}")
        if not callable(self.fn):
            raise UserInputError(f"Observable {self.name!r}: fn must be callable")
        if self.shape and len(self.shape) != len(self.dims):
            raise UserInputError(f"Observable {self.name!r}: shape {self.shape} and dims "
                                 f"{self.dims} must have the same length")


def _from_observed(key: str) -> Callable[[Simulation, dict[str, np.ndarray]], Any]:
    def fn(sim: Simulation, observed: dict[str, np.ndarray]) -> np.ndarray:
        return observed[key]

    fn.__name__ = f"observed_{key}"
    return fn


def builtin_observables(n_compartments: int) -> list[Observable]:
    """The observables every run samples (layout and units: ``docs/files.md``)."""
    from granular_clock.io.runfile import TIMESERIES_LAYOUT as L

    def o(name: str, fn, dims: tuple[str, ...]) -> Observable:
        return Observable(name, fn, dims, dtype=L[name][1], units=L[name][2],
                          description=L[name][3], fresh=True)

    out = [
        o("t", lambda sim, observed: sim.time, ()),
        o("n_left", _from_observed("n_left"), ("species",)),
        o("temperature", _from_observed("temperature"), ("species",)),
    ]
    if n_compartments == 2:
        out.append(o("mean_height", _from_observed("mean_height"), ("species", "side")))
    out += [
        o("occupancy", _from_observed("occupancy"), ("species", "compartment")),
        o("compartment_temperature", _from_observed("compartment_temperature"),
          ("species", "compartment")),
        o("compartment_height", _from_observed("mean_height"), ("species", "compartment")),
        o("collisions", lambda sim, observed: sim.collisions, ()),
        o("events", lambda sim, observed: sim.state["counts"].copy(), ("kind",)),
    ]
    return out


class Operation:
    """Base class of the run's operations: a trigger and ``act``."""

    priority = 50

    def __init__(self, trigger: Trigger) -> None:
        if not isinstance(trigger, Trigger):
            from granular_clock.errors import UserInputError

            raise UserInputError(f"{type(self).__name__}: trigger must be a Trigger "
                                 f"(Periodic, EveryCollisions, WallClock...), got {trigger!r}")
        self.trigger = trigger

    def act(self, run: Run) -> None:
        raise NotImplementedError

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps of this operation (its trigger's position)."""
        return self.trigger.state()

    def restore(self, state: dict[str, Any]) -> None:
        self.trigger.restore(state)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.trigger!r})"


class Sampler(Operation):
    """One row of every observable per firing, kept until the run file takes it.

    The run samples on ``Periodic(config.sample_interval)``: ``t_k = k dt``."""

    priority = 10

    def __init__(self, trigger: Trigger, observables: list[Observable]) -> None:
        super().__init__(trigger)
        self.observables = list(observables)
        self.rows: dict[str, list[Any]] = {o.name: [] for o in self.observables}
        self.taken = 0

    def add(self, observable: Observable) -> None:
        if observable.name in self.rows:
            from granular_clock.errors import UserInputError

            raise UserInputError(f"an observable named {observable.name!r} is already "
                                 "sampled; choose another name")
        self.observables.append(observable)
        self.rows[observable.name] = []

    def act(self, run: Run) -> None:
        sim = run.sim
        observed = sim.observe()
        rows = self.rows
        for o in self.observables:
            value = o.fn(sim, observed)
            rows[o.name].append(value if o.fresh else np.array(value, dtype=o.dtype))
        self.taken += 1

    @property
    def pending(self) -> int:
        return len(self.rows["t"]) if "t" in self.rows else 0

    def drain(self, shapes: dict[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
        """The rows taken since the last drain, as arrays ``[k, *shape]``; cleared."""
        out = {}
        for o in self.observables:
            rows = self.rows[o.name]
            out[o.name] = np.array(rows, dtype=o.dtype).reshape(len(rows), *shapes[o.name])
            self.rows[o.name] = []
        return out


class SnapshotWriter(Operation):
    """Positions and velocities of every disc (``x, y, vx, vy`` [N]) per firing."""

    priority = 20
    FIELDS = ("x", "y", "vx", "vy")

    def __init__(self, trigger: Trigger) -> None:
        super().__init__(trigger)
        self.t: list[float] = []
        self.frames: dict[str, list[np.ndarray]] = {k: [] for k in self.FIELDS}
        self.taken = 0

    def act(self, run: Run) -> None:
        snap = run.sim.snapshot()
        self.t.append(run.sim.time)
        for k in self.FIELDS:
            self.frames[k].append(snap[k])
        self.taken += 1

    @property
    def pending(self) -> int:
        return len(self.t)

    def pending_bytes(self, n_discs: int) -> int:
        return self.pending * n_discs * 8 * len(self.FIELDS)

    def drain(self, n_discs: int) -> dict[str, np.ndarray]:
        out = {"t": np.array(self.t, dtype=np.float64)}
        for k in self.FIELDS:
            out[k] = np.array(self.frames[k], dtype=np.float64).reshape(-1, n_discs)
            self.frames[k] = []
        self.t = []
        return out


class Checkpointer(Operation):
    """Commits the engine state and the rows made since the last checkpoint to the
    run file (every ``config.checkpoint_interval`` wall seconds by default)."""

    priority = 80

    def act(self, run: Run) -> None:
        run.checkpoint()


class Progress(Operation):
    """Calls ``callback(time, collisions)`` (by default after every engine call)."""

    priority = 90

    def __init__(self, callback: Callable[[float, int], None],
                 trigger: Trigger | None = None) -> None:
        super().__init__(EveryCall() if trigger is None else trigger)
        self.callback = callback

    def act(self, run: Run) -> None:
        self.callback(run.sim.time, run.sim.collisions)


class Action(Operation):
    """A user function ``action(run)`` called at every firing of ``trigger``.

    It may read the simulation (``run.sim``), stop the run (``run.request_stop()``)
    or change it; a change of the dynamics must be recorded with
    ``run.record_change(what)``, which writes it into the run file's history (the
    file's configuration then no longer describes the whole run)."""

    priority = 50

    def __init__(self, action: Callable[[Run], None], trigger: Trigger) -> None:
        super().__init__(trigger)
        if not callable(action):
            from granular_clock.errors import UserInputError

            raise UserInputError(f"Action: action must be callable, got {action!r}")
        self.action = action

    def act(self, run: Run) -> None:
        self.action(run)

    def __repr__(self) -> str:
        name = getattr(self.action, "__name__", type(self.action).__name__)
        return f"Action({name}, {self.trigger!r})"


__all__ = [
    "Action",
    "Checkpointer",
    "EveryCall",
    "Observable",
    "Operation",
    "Periodic",
    "Progress",
    "Sampler",
    "SnapshotWriter",
    "WallClock",
    "builtin_observables",
]
