"""The engine side of the live view: a `Run` in a
process of its own, with one more operation that publishes frames and obeys the
page's controls.

The worker runs the ordinary run lifecycle (its file is an ordinary run file,
append-only, with checkpoints), plus a `LiveOperation` fired by a
`Pace` trigger: about every ``1 / fps`` wall seconds, or when the engine
reaches the simulated time the chosen speed allows.  At each firing it hands the
latest frame (positions, occupancy, temperatures) to the server without waiting
(a slow viewer drops frames, it never slows the engine) and applies the
commands that came in:

``pause`` / ``resume``
    The engine waits inside the operation (the simulated clock stops).
``gamma``, ``alpha``
    Checked as the configuration checks them, and ``gamma`` also against the
    clock (`granular_clock.live.server.check_resolvable`: a floor so hot
    that the clock could not resolve a disc's flight is refused); then
    written into the engine's parameters (the thermal floor's temperature
    ``T_G`` from ``gamma``; the restitution coefficient); each change goes into
    the run file's history (``Run.record_change``).  Nothing the engine has
    already predicted depends on them, so the change acts from the next floor
    contact or collision on.
``speed``
    Simulated time per wall second (``inf``: as fast as the engine goes).
``save``
    Commits a checkpoint: the file then holds the run so far, its changes
    included.
``reset``
    Ends this run (its file complete) and starts a new one from the initial
    state, with the current ``gamma`` and ``alpha``, in ``NAME-1.h5``, ...: the
    next of these names that is not an existing file (with ``overwrite``, the
    next in turn, replaced).
``quit``
    Ends the run (its file complete) and the worker.

A run changed while running is not the run its configuration describes: the
file's history lists every change with the time and collision count it was
made at.  Changes of the vibrating plate's amplitude or frequency would
invalidate the floor contacts already predicted and are refused while running.
"""

from __future__ import annotations

import math
import os
import queue
import time
from pathlib import Path
from typing import Any

import numpy as np

from granular_clock.md.operations import Operation
from granular_clock.md.triggers import Trigger

#: Frames per second the worker aims at.
FPS = 25.0


def frame_interval(n_discs: int) -> float:
    """Wall seconds between frames: 1/25 s up to 6,000 discs, then growing with N
    (a 60,000-disc frame is 480 kB) so that the page keeps up."""
    return max(1.0 / FPS, n_discs / 6000.0 / FPS)


class Pace(Trigger):
    """Fires every ``interval`` wall seconds, and stops the engine where the speed
    (simulated time per wall second) says the next frame is due."""

    def __init__(self, interval: float) -> None:
        self.interval = interval
        self.speed = math.inf
        self.next_wall = 0.0
        self.next_sim = math.inf
        self.last_sim = 0.0

    def next_time(self) -> float:
        return self.next_sim

    def due(self, time: float, collisions: int, wall: float) -> bool:
        return wall >= self.next_wall or time >= self.next_sim

    def fired(self, time: float, collisions: int, wall: float) -> None:
        self.last_sim = time
        self.next_sim = time + self.speed * self.interval if math.isfinite(self.speed) \
            else math.inf


class LiveOperation(Operation):
    """Publishes frames and applies the page's commands (see the module docstring)."""

    priority = 85

    def __init__(self, trigger: Pace, commands: Any, replies: Any, frames: Any) -> None:
        super().__init__(trigger)
        self.trigger: Pace = trigger
        self.commands = commands
        self.replies = replies
        self.frames = frames
        self.paused = False
        self.reset = False
        self.quit = False
        self.wall0 = time.perf_counter()
        self.coll0 = 0
        self.parent = os.getppid()
        self.rate = 0.0

    # -- frames ------------------------------------------------------------------------
    def publish(self, run: Any) -> None:
        sim = run.sim
        snap = sim.snapshot()
        observed = sim.observe()
        now = time.perf_counter()
        if now > self.wall0:
            self.rate = (sim.collisions - self.coll0) / (now - self.wall0)
        frame = {
            "t": sim.time, "collisions": sim.collisions, "rate": self.rate,
            "paused": self.paused, "gamma": run.config.gamma, "alpha": run.config.alpha,
            "speed": self.trigger.speed, "path": str(run.path),
            "occupancy": observed["occupancy"].tolist(),
            "temperature": observed["temperature"].tolist(),
            "floor_y": sim.floor_height(),
            "x": snap["x"].astype(np.float32), "y": snap["y"].astype(np.float32),
        }
        try:
            self.frames.put_nowait(frame)
        except queue.Full:
            pass  # the viewer is behind: drop the frame, never wait

    # -- commands ----------------------------------------------------------------------
    def apply(self, run: Any, command: dict[str, Any]) -> tuple[bool, str]:
        from granular_clock.md import layout

        cmd, raw = command.get("cmd"), command.get("value")
        sim = run.sim

        def number() -> float:
            """The command's value as a float (a UserInputError if there is none)."""
            if isinstance(raw, bool) or not isinstance(raw, int | float | str):
                from granular_clock.errors import UserInputError

                raise UserInputError(f"{cmd} needs a number, got {raw!r}")
            return float(raw)  # a ValueError for a string that is not a number

        if cmd == "pause":
            self.paused = True
            return True, f"paused at t = {sim.time:.6g}"
        if cmd == "resume":
            self.paused = False
            self.wall0, self.coll0 = time.perf_counter(), sim.collisions
            return True, "running"
        if cmd == "speed":
            value = number()
            self.trigger.speed = value
            self.trigger.fired(sim.time, sim.collisions, time.perf_counter())
            return True, f"speed {value:g} per second"
        if cmd in ("gamma", "alpha"):
            from granular_clock.live.server import checked_change

            value = number()
            new = checked_change(run.config, cmd, value)  # the configuration's rule
            if cmd == "gamma":
                from granular_clock.live.server import check_resolvable

                check_resolvable(new, sim.time)  # the clock must still move
            if cmd == "gamma":
                sim.fp[layout.P_TG] = new.T_G
            else:
                sim.fp[layout.P_ALPHA] = new.alpha
            run.config = new
            run.record_change({"set": cmd, "value": value, "by": "live view"})
            return True, f"{cmd} = {value:g} from t = {sim.time:.6g}"
        if cmd in ("floor_amplitude", "floor_frequency"):
            return False, (f"{cmd} cannot change while the run goes on (the floor contacts "
                           "already predicted would be wrong); set it at the start")
        if cmd == "save":
            run.checkpoint()
            return True, f"saved {run.path} at t = {sim.time:.6g}"
        if cmd == "reset":
            self.reset = True
            run.request_stop()
            return True, "reset: a new run from the initial state"
        if cmd == "quit":
            self.quit = True
            run.request_stop()
            return True, "stopping"
        return False, f"unknown command {cmd!r}"

    def serve_commands(self, run: Any, timeout: float) -> None:
        from granular_clock.errors import UserInputError

        deadline = time.perf_counter() + timeout
        while True:
            remaining = deadline - time.perf_counter()
            try:
                command = self.commands.get(timeout=max(remaining, 0.0)) if remaining > 0 \
                    else self.commands.get_nowait()
            except queue.Empty:
                return
            try:
                ok, message = self.apply(run, command)
            except (UserInputError, ValueError, TypeError) as exc:
                ok, message = False, str(exc)
            self.replies.put({"id": command.get("id"), "ok": ok, "message": message})
            if self.quit or self.reset:
                return

    def act(self, run: Any) -> None:
        if os.getppid() != self.parent:  # the server is gone: end the run, keep the file
            self.quit = True
            run.request_stop()
            return
        self.publish(run)
        wall = time.perf_counter()
        # frames on a fixed grid of wall time (a late frame does not push the next
        # one back), never more than one interval behind
        self.trigger.next_wall = max(self.trigger.next_wall + self.trigger.interval,
                                     wall - self.trigger.interval)
        self.serve_commands(run, 0.0)
        while self.paused and not (self.quit or self.reset):
            self.serve_commands(run, self.trigger.interval)
            self.publish(run)
            self.trigger.next_wall = time.perf_counter() + self.trigger.interval
        if math.isfinite(self.trigger.speed):  # do not run ahead of the chosen speed
            ahead = (run.sim.time - self.trigger.last_sim) / self.trigger.speed - (
                time.perf_counter() - wall)
            if ahead > 0:
                self.serve_commands(run, min(ahead, 1.0))


def reset_name(path: Path, part: int, overwrite: bool) -> tuple[Path, int]:
    """The file of the run after reset number ``part`` and the part it is:
    ``NAME-part.h5``, or (without ``overwrite``) the first ``NAME-k.h5`` with
    ``k >= part`` that is not an existing file."""
    while True:
        target = path.with_name(f"{path.stem}-{part}{path.suffix}")
        if overwrite or not os.path.lexists(target):
            return target, part
        part += 1


def worker_main(config_json: str, out: str, commands: Any, replies: Any, frames: Any,
                command_line: str, files: Any = None, overwrite: bool = False) -> None:
    """The worker process: runs until a ``quit`` command (see the module docstring).

    ``files`` (a queue) gets ``("file", path)`` as each run starts and
    ``("error", message)`` for bad input (a file another process is writing):
    the server says it in one line.
    """
    import logging

    from granular_clock.config import SimulationConfig
    from granular_clock.errors import UserInputError
    from granular_clock.md.run import Run

    logging.basicConfig(level=logging.WARNING)
    config = SimulationConfig.from_json(config_json)
    path = Path(out)
    part = 0
    speed = math.inf
    while True:
        if part == 0:
            target = path
        else:
            target, part = reset_name(path, part, overwrite)
        run = Run(config, out=target, handle_signals=False, overwrite=True,
                  command=command_line)
        run.call_seconds = 0.5 / FPS
        pace = Pace(frame_interval(config.n_discs))
        pace.speed = speed
        live = LiveOperation(pace, commands, replies, frames)
        run.add(live)
        if files is not None:
            files.put(("file", str(target)))
        try:
            run.run()
        except UserInputError as exc:
            if files is None:
                raise
            files.put(("error", str(exc)))
            return
        if live.quit or not live.reset:
            return
        config, speed, part = run.config, pace.speed, part + 1
