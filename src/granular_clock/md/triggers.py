"""When a run's operations act: every ``dt`` of simulated time, every ``k``
collisions, every ``s`` wall seconds, or after every call into the compiled loop.

A trigger is asked two things by the run loop
([`granular_clock.md.run.Run`][granular_clock.md.run.Run]): where the engine must stop so that it
can fire exactly ([`Trigger.next_time`][granular_clock.md.triggers.Trigger.next_time] in simulated
time, [`Trigger.next_collisions`][granular_clock.md.triggers.Trigger.next_collisions] in
collisions), and, after each call into the engine, whether it fires now
([`Trigger.due`][granular_clock.md.triggers.Trigger.due]). Simulated-time triggers fire on the exact
grid ``t_k = phase + k dt`` (the engine stops there: its flights are lazy, so stopping does not
change the trajectory); collision triggers at exactly every ``k``-th collision; wall-clock triggers
at the first return from the engine after ``s`` seconds (the engine returns at least every ~0.1 s).

Every trigger's state (`Trigger.state`: a simulated-time trigger's next
index, a collision trigger's next count) is saved with each checkpoint of the run
file, and restored (`Trigger.restore`) when the run is resumed, so a
resumed run fires exactly where the uninterrupted one does (never twice at the
resume point).  A trigger without a saved state (an operation added only on
resume, or a file from before the states were saved) starts at the resume with
`Trigger.resume_at`.
"""

from __future__ import annotations

import math
import time as _time
from typing import Any

import numpy as np

from granular_clock.errors import UserInputError

NEVER_COLLISIONS = int(np.iinfo(np.int64).max)


class Trigger:
    """Base class: never fires unless a subclass says so."""

    def next_time(self) -> float:
        """Simulated time at which the engine must stop for this trigger (inf: none)."""
        return math.inf

    def next_collisions(self) -> int:
        """Collision count at which the engine must stop for this trigger."""
        return NEVER_COLLISIONS

    def due(self, time: float, collisions: int, wall: float) -> bool:
        """Whether it fires now (the run then calls ``fired``)."""
        return False

    def fired(self, time: float, collisions: int, wall: float) -> None:
        """Move on to the next firing."""

    def reset_wall(self, wall: float) -> None:
        """Start wall-clock counting at ``wall`` (the run's start)."""

    def resume_at(self, time: float, collisions: int) -> None:
        """Start in a run resumed at ``time`` and ``collisions`` without a saved
        state: at the first firing at or after that moment."""

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps (JSON-able numbers), for `restore`."""
        return {}

    def restore(self, state: dict[str, Any]) -> None:
        pass


class Periodic(Trigger):
    """Every ``dt`` of simulated time, on the grid ``t_k = phase + k dt``.

    Parameters
    ----------
    dt : float
        Period in simulation time units ``sqrt(sigma1/g)``; > 0.
    phase : float
        Time of the first firing (default 0: the initial state).
    """

    def __init__(self, dt: float, phase: float = 0.0) -> None:
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise UserInputError(f"Periodic(dt={dt!r}): dt must be a finite number > 0")
        self.dt = float(dt)
        self.phase = float(phase)
        self.index = 0

    def __repr__(self) -> str:
        return f"Periodic(dt={self.dt:g}, phase={self.phase:g})"

    def next_time(self) -> float:
        return self.phase + self.index * self.dt

    def due(self, time: float, collisions: int, wall: float) -> bool:
        return time >= self.next_time()

    def fired(self, time: float, collisions: int, wall: float) -> None:
        self.index += 1

    def skip_to(self, time: float) -> None:
        """Move the grid index to the first ``t_k >= time`` (an operation added
        to a run already under way)."""
        self.index = max(self.index, int(math.ceil((time - self.phase) / self.dt)))

    def resume_at(self, time: float, collisions: int) -> None:
        self.skip_to(time)

    def state(self) -> dict[str, Any]:
        return {"index": self.index}

    def restore(self, state: dict[str, Any]) -> None:
        self.index = int(state.get("index", self.index))


class EveryCollisions(Trigger):
    """Every ``k`` disc--disc collisions (counted from the run's start)."""

    def __init__(self, k: int) -> None:
        if not (isinstance(k, int | np.integer) and k >= 1):
            raise UserInputError(f"EveryCollisions(k={k!r}): k must be an integer >= 1")
        self.k = int(k)
        self.next = self.k

    def __repr__(self) -> str:
        return f"EveryCollisions({self.k})"

    def next_collisions(self) -> int:
        return self.next

    def due(self, time: float, collisions: int, wall: float) -> bool:
        return collisions >= self.next

    def fired(self, time: float, collisions: int, wall: float) -> None:
        self.next = (collisions // self.k + 1) * self.k

    def resume_at(self, time: float, collisions: int) -> None:
        """The first multiple of ``k`` at or after ``collisions`` (not 0)."""
        self.next = max(self.next, -(-int(collisions) // self.k) * self.k)

    def state(self) -> dict[str, Any]:
        return {"next": self.next}

    def restore(self, state: dict[str, Any]) -> None:
        self.next = int(state.get("next", self.next))


class WallClock(Trigger):
    """Every ``seconds`` of wall-clock time (at the first return from the engine
    after that; the engine returns about every 0.1 s)."""

    def __init__(self, seconds: float) -> None:
        if not (isinstance(seconds, int | float) and seconds >= 0 and math.isfinite(seconds)):
            raise UserInputError(f"WallClock(seconds={seconds!r}): must be a number >= 0")
        self.seconds = float(seconds)
        self.last = _time.perf_counter()

    def __repr__(self) -> str:
        return f"WallClock({self.seconds:g})"

    def reset_wall(self, wall: float) -> None:
        self.last = wall

    def due(self, time: float, collisions: int, wall: float) -> bool:
        return wall - self.last >= self.seconds

    def fired(self, time: float, collisions: int, wall: float) -> None:
        self.last = wall


class EveryCall(Trigger):
    """After every call into the compiled loop (progress bars, live views)."""

    def __repr__(self) -> str:
        return "EveryCall()"

    def due(self, time: float, collisions: int, wall: float) -> bool:
        return True
