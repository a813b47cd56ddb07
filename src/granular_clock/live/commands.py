"""``granular-clock live`` and ``granular-clock view``: watch a run in the browser.

``live [the simulate flags or --config]`` starts the engine in a worker process
(`granular_clock.live.worker`) and serves the page on ``127.0.0.1`` (the
port given with ``--port``, or one the system chooses; the address is printed,
with the token the server made at start: ``http://127.0.0.1:PORT/?token=...``,
see `granular_clock.live.server`).  ``--host`` other than this machine's
loopback serves the page and its controls to the network: a warning says so.
``view RUN.h5`` replays a finished or running file in the same page, with a time
slider over its snapshots and its time series; a file still being written is
read again whenever it has changed (its committed prefix), so the page grows
with it.  Ctrl-C (or SIGTERM) stops the server; in ``live`` the run is ended
first, so its file is complete.

A reset in ``live`` starts a new run in ``NAME-1.h5``, ``NAME-2.h5``, ... for
``--out NAME.h5``, taking the next name that is not an existing file: a reset
never replaces a file.  With ``--overwrite`` it takes ``NAME-1.h5``, ... in turn
and replaces them, as ``--overwrite`` replaces ``--out``.  At the end ``live``
names the file written last.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import queue
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from granular_clock.errors import UserInputError

#: Seconds the server waits for the worker to answer a control.
REPLY_SECONDS = 10.0


def register(subparsers: argparse._SubParsersAction) -> None:
    from granular_clock.md.commands import add_config_arguments

    p = subparsers.add_parser(
        "live", help="run the simulation and watch it in the browser",
        description="Run the simulation in a worker process and serve a live view "
        "(discs, occupancy, temperatures, controls) on 127.0.0.1.")
    add_config_arguments(p)
    p.add_argument("--out", metavar="FILE", default="live.h5",
                   help="run file of the live run (live.h5; a reset starts live-1.h5, ..., "
                   "the next name that is not an existing file)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out (and, at a reset, an existing live-1.h5, ...)")
    _server_arguments(p)
    p.set_defaults(handler=live_command)

    v = subparsers.add_parser(
        "view", help="replay a run file in the browser",
        description="Serve a run file's snapshots and time series in the live view's "
        "page, with a time slider (the run may still be going).")
    v.add_argument("run", metavar="RUN.h5")
    _server_arguments(v)
    v.set_defaults(handler=view_command)


def _server_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", type=int, default=0,
                   help="port on 127.0.0.1, 1..65535 (default 0: one the system chooses)")
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to serve on (default 127.0.0.1: this machine only; any "
                   "other serves the controls to the network, to whoever has the address "
                   "with its token)")
    p.add_argument("--quiet", action="store_true", help="print only the address")


def _info(config: Any, mode: str, **more: Any) -> dict[str, Any]:
    from granular_clock.md.simulation import Simulation

    sim = Simulation(config)
    return {
        "mode": mode, "W": config.W, "H": config.H,
        "segments": np.clip(sim.segments, 0.0, config.H).tolist(),
        "diameter": sim.diameter.tolist(), "species": sim.species.tolist(),
        "species_names": [s.name for s in config.species],
        "n_compartments": config.n_compartments, "floor": config.floor,
        "gamma": config.gamma, "alpha": config.alpha, **more,
    }


class LiveBackend:
    """The worker process and the queues to it."""

    def __init__(self, config: Any, out: Path, command_line: str,
                 overwrite: bool = False) -> None:
        from granular_clock.live.worker import worker_main

        ctx = mp.get_context("spawn")
        self.commands = ctx.Queue()
        self.replies = ctx.Queue()
        self.frames = ctx.Queue(maxsize=2)
        self.files = ctx.Queue()  # ("file", path) at each run's start, ("error", message)
        self.written: list[Path] = []
        self.error: str | None = None
        self.process = ctx.Process(
            target=worker_main, args=(config.to_json(), str(out), self.commands,
                                      self.replies, self.frames, command_line, self.files,
                                      overwrite),
            daemon=True)
        self.lock = threading.Lock()
        self.next_id = 0
        # the worker ignores Ctrl-C (it is sent to the whole process group, and the
        # worker would print a traceback): the server ends it with a quit command
        # (an ignored SIGINT is inherited through exec, and Python keeps it ignored)
        if threading.current_thread() is not threading.main_thread():
            self.process.start()  # (signals are the main thread's: a LiveView made
            return                # in another thread starts its worker as it is)
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            self.process.start()
        finally:
            signal.signal(signal.SIGINT, old)

    def _drain_files(self) -> None:
        while True:
            try:
                kind, text = self.files.get_nowait()
            except (queue.Empty, EOFError, OSError, ValueError):
                return
            if kind == "file":
                self.written.append(Path(text))
            else:
                self.error = text

    @property
    def last_file(self) -> Path | None:
        """The file of the run started last (a reset starts a new one)."""
        self._drain_files()
        return self.written[-1] if self.written else None

    def control(self, command: dict[str, Any]) -> dict[str, Any]:
        if not self.process.is_alive():
            return {"ok": False, "message": "the simulation has stopped"}
        with self.lock:
            self.next_id += 1
            command = {**command, "id": self.next_id}
            self.commands.put(command)
            deadline = time.time() + REPLY_SECONDS
            while time.time() < deadline:
                try:
                    reply = self.replies.get(timeout=0.2)
                except queue.Empty:
                    continue
                if reply.get("id") == command["id"]:
                    return {"ok": bool(reply["ok"]), "message": str(reply["message"])}
        return {"ok": False, "message": "the simulation did not answer in time"}

    def pump(self, hub: Any) -> None:
        """Forward frames from the worker to the viewers (a thread)."""
        while self.process.is_alive() or not self.frames.empty():
            try:
                frame = self.frames.get(timeout=0.2)
            except queue.Empty:
                continue
            except (EOFError, OSError):
                break
            hub.publish(frame)

    def stop(self, timeout: float = 60.0) -> int | None:
        if self.process.is_alive():
            self.commands.put({"cmd": "quit", "id": -1})
            self.process.join(timeout)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(5)
        self._drain_files()
        return self.process.exitcode


class ViewBackend:
    """A run file's snapshots and time series, read when asked."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.lock = threading.Lock()
        self.stamp: tuple[int, int, int] | None = None
        self.refresh()

    def _stamp(self) -> tuple[int, int, int] | None:
        try:
            st = self.path.stat()
        except OSError:
            return None
        return (st.st_ino, st.st_size, st.st_mtime_ns)

    def refresh(self) -> None:
        """Read the file again if it changed since it was read (a run still being
        written: its committed prefix grows); a file that cannot be read at this
        moment (mid-replace) keeps the last reading."""
        from granular_clock.errors import FileFormatError
        from granular_clock.io import read_run

        with self.lock:
            stamp = self._stamp()
            if stamp is not None and stamp == self.stamp:
                return
            try:
                self.run = read_run(self.path, load_snapshots=False)
            except FileFormatError:
                if self.stamp is None:
                    raise
                return
            self.stamp = stamp

    @property
    def frames(self) -> int:
        snaps = self.run.snapshots
        return 0 if snaps is None else len(snaps["t"])

    def control(self, command: dict[str, Any]) -> dict[str, Any]:
        return {"ok": False, "message": "this is a replay of a file: no controls"}

    def frame(self, index: int) -> dict[str, Any]:
        from granular_clock.live.server import encode_positions

        self.refresh()
        snaps = self.run.snapshots
        if snaps is None:
            final = self.run.final
            return {"t": float(final["t"]), "x": encode_positions(final["x"]),
                    "y": encode_positions(final["y"]), "index": 0, "final": True}
        n = len(snaps["t"])
        if not 0 <= index < n:
            raise IndexError(f"snapshot {index} out of range 0..{n - 1}")
        return {"t": float(snaps["t"][index]), "index": index,
                "x": encode_positions(snaps["x"][index]),
                "y": encode_positions(snaps["y"][index])}

    def series(self) -> dict[str, Any]:
        """The time series so far, the number of snapshots and whether the file
        is complete (the page asks again while it is not)."""
        self.refresh()
        ts = self.run.timeseries
        return {"t": np.asarray(ts["t"]).tolist(),
                "occupancy": np.asarray(ts["occupancy"] if "occupancy" in ts
                                        else ts["n_left"][..., None]).tolist(),
                "temperature": np.asarray(ts["temperature"]).tolist(),
                "frames": self.frames, "complete": bool(self.run.complete)}


def _close(server: Any) -> None:
    """End every viewer's stream, stop serving and release the port."""
    server.hub.close()
    server.shutdown()
    server.server_close()


def _server(args: argparse.Namespace, backend: Any, info: dict[str, Any],
            config: Any) -> Any:
    """The server on ``--host``/``--port`` (one line, exit 2, if it cannot be)."""
    from granular_clock.live.server import LiveServer

    if isinstance(args.port, bool) or not 0 <= args.port <= 65535:
        raise UserInputError(f"--port must be in 0..65535 (0: one the system chooses), "
                             f"got {args.port}")
    try:
        return LiveServer(args.port, backend, info, host=args.host, config=config)
    except (OSError, OverflowError, UnicodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise UserInputError(f"--host {args.host} --port {args.port}: cannot serve there "
                             f"({reason})") from exc


def _serve(server: Any, args: argparse.Namespace, what: str, stop: Any) -> int:
    from granular_clock.live.server import is_loopback

    thread = _start_serving(server)
    print(f"granular-clock {what}: {server.url} (Ctrl-C to stop)", flush=True)
    if not is_loopback(args.host):
        print(f"granular-clock {what}: warning: --host {args.host} serves this page "
              f"{'and its controls ' if what == 'live' else ''}to the network: anyone "
              "who has the address with its token can watch"
              f"{' and change the run' if what == 'live' else ''}", file=sys.stderr,
              flush=True)

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        while thread.is_alive():
            thread.join(0.5)
            if stop is not None and stop():
                break
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, old)
    return 0


def _start_serving(server: Any) -> threading.Thread:
    from granular_clock.live.server import serve_in_thread

    return serve_in_thread(server)


def live_command(args: argparse.Namespace) -> int:
    from granular_clock.io.preflight import OutputLock, check_output
    from granular_clock.md.commands import config_from_args

    config = config_from_args(args)
    if args.duration is None and args.collisions is None:
        config = config.replace(duration=1e15, collisions=None)  # until stopped
    out = check_output(args.out, overwrite=args.overwrite,
                       exists_hint="replace it with --overwrite or choose another --out")
    with OutputLock(out):  # another process writing --out: one line now, not later
        pass
    info = _info(config, "live")
    server = _server(args, None, info, config)
    backend = None
    try:
        backend = LiveBackend(config, out, getattr(args, "command_line", "granular-clock live"),
                              overwrite=args.overwrite)
        server.backend = backend
        pump = threading.Thread(target=backend.pump, args=(server.hub,), daemon=True)
        pump.start()
        _serve(server, args, "live", stop=lambda: not backend.process.is_alive())
    finally:
        code = backend.stop() if backend is not None else None
        _close(server)
    assert backend is not None
    if backend.error is not None:
        raise UserInputError(backend.error)
    last = backend.last_file or out
    if not args.quiet:
        earlier = [str(p) for p in backend.written[:-1]]
        more = f" (after {len(earlier)} reset{'s' * (len(earlier) > 1)}: earlier runs in " \
            f"{', '.join(earlier)})" if earlier else ""
        print(f"granular-clock live: the run is in {last}{more}", file=sys.stderr)
    return 0 if code in (0, None) else 1


def view_command(args: argparse.Namespace) -> int:
    path = Path(args.run)
    backend = ViewBackend(path)
    info = _info(backend.run.config, "view", frames=backend.frames, path=str(path))
    server = _server(args, backend, info, backend.run.config)
    try:
        _serve(server, args, "view", stop=None)
    finally:
        _close(server)
    return 0


class LiveView:
    """The live view inside Jupyter: ``view = LiveView(config)`` starts the worker
    and the server in the background; the notebook shows the page in an iframe
    (``_repr_html_``); ``view.stop()`` ends the run (its file complete) and the
    server.  The page and its controls are those of ``granular-clock live``.

    Parameters
    ----------
    config : SimulationConfig
        Without ``collisions`` the run goes on until stopped (its ``duration`` is
        not used).
    out : path
        The run file (``live.h5``; replaced).  A reset starts ``live-1.h5``, ...,
        the next name that is not an existing file.
    port : int
        Port on 127.0.0.1 (0: one the system chooses).

    ``url`` is the page's address with the server's token (the iframe's
    address); ``token`` the token alone, for requests made from Python.
    """

    def __init__(self, config: Any, out: str | Path = "live.h5", port: int = 0,
                 height: int = 700) -> None:
        from granular_clock.live.server import LiveServer, serve_in_thread

        if config.collisions is None:
            config = config.replace(duration=1e15)
        self.config = config
        self.out = Path(out)
        self.height = height
        self.server = LiveServer(port, None, _info(config, "live"), config=config)
        self.backend = LiveBackend(config, self.out, "LiveView (Python)")
        self.server.backend = self.backend
        threading.Thread(target=self.backend.pump, args=(self.server.hub,), daemon=True).start()
        self._thread = serve_in_thread(self.server)

    @property
    def url(self) -> str:
        return self.server.url

    @property
    def base_url(self) -> str:
        """``http://127.0.0.1:PORT/`` (routes go after it; add ``?token=``)."""
        return self.server.base_url

    @property
    def token(self) -> str:
        return self.server.token

    def _repr_html_(self) -> str:
        import html

        return (f'<iframe src="{html.escape(self.url)}" width="100%" height="{self.height}" '
                'style="border: 0"></iframe>')

    def control(self, cmd: str, value: Any = None) -> dict[str, Any]:
        """Send a control as the page would (``view.control("gamma", 0.4)``);
        ``ValueError`` for a value the configuration refuses."""
        from granular_clock.live.server import check_control

        message = {"cmd": cmd} if value is None else {"cmd": cmd, "value": value}
        return self.backend.control(check_control(message, self.config))

    def stop(self) -> Path:
        """End the run and the server; returns the file written last (after a
        reset, the newest run's)."""
        self.backend.stop()
        _close(self.server)
        return self.backend.last_file or self.out
