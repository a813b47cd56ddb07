"""The browser side of the live view: a small HTTP server on ``127.0.0.1``.

Routes (all JSON but the page):

``GET /``           the page (``live/page.html``: canvas, plots, controls; no
                    network assets, it works offline)
``GET /info``       the box, the discs' diameters and species, the mode
                    (``live`` or ``view``), the number of snapshots (view)
``GET /stream``     Server-Sent Events, one ``frame`` per message: time,
                    collisions, rate, ``paused``, ``gamma``, ``alpha``, ``speed``,
                    occupancy ``[S][K]``, temperatures ``[S]``, the floor's height,
                    and the discs' ``x`` and ``y`` as base64 float32
``POST /control``   ``{"cmd": ..., "value": ...}`` -> ``{"ok": bool, "message": str}``;
                    refused (``ok: false``, HTTP 400) when malformed or out of range
``GET /frame?i=K``  (view) snapshot ``K``;  ``GET /series`` (view) the time series

``GET /series`` in ``live`` mode answers the occupancy and temperatures of the
frames published so far in this run (the page draws them on load, then adds
the frames of the stream); ``GET /frame`` is for ``view`` only (a JSON 404 in
``live``).

Every viewer gets every frame the worker publishes while it is connected; a
viewer that closes mid-stream only ends its own stream.

Who may talk to it.  Each server makes a token at start
(`secrets.token_urlsafe`); the address it prints carries it
(``http://127.0.0.1:PORT/?token=...``), the page reads it from its own address
and sends it with every request (the query parameter ``token``, or the header
``X-Token``).  Every route but the page itself needs it (HTTP 403 otherwise).
Every request must name the server in its ``Host`` header as
``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT`` or ``NAME:PORT`` for the
``--host NAME`` it serves on (with a wildcard ``--host`` such as ``0.0.0.0``,
also this machine's host name, its fully qualified name and their addresses),
which defeats DNS rebinding; a request with an ``Origin`` header naming any
other site is refused, so a web page elsewhere cannot send controls.  Refusals
are JSON ``{"ok": false, "message": ...}`` with HTTP 403.

Control values are checked as the configuration checks them
(`replace` of the run's
configuration, the one rule for ``gamma`` and ``alpha``), and a ``gamma`` whose
floor temperature ``T_G = gamma m g H`` is not a finite number is refused too;
the worker also refuses a ``gamma`` so large that the clock could no longer
resolve a disc's flight (`check_resolvable`).
"""

from __future__ import annotations

import base64
import functools
import hmac
import ipaddress
import json
import math
import secrets
import socket
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlparse

import numpy as np

#: Controls the page may send.  ``gamma`` and ``alpha`` are checked by the
#: configuration (`checked_change`); the others with the limits given here.
CONTROLS: dict[str, tuple[float, float, str] | str | None] = {
    "pause": None, "resume": None, "save": None, "reset": None,
    "gamma": "config", "alpha": "config",
    "speed": (0.0, math.inf, "a number > 0 of simulated time per wall second, or inf"),
    "floor_amplitude": (0.0, math.inf, "a number >= 0"),
    "floor_frequency": (0.0, math.inf, "a number >= 0"),
}

#: Names every server answers to (with its port), whatever ``--host`` is.
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")

#: ``--host`` values that mean every interface of this machine.
WILDCARD_HOSTS = ("", "0.0.0.0", "::")

#: The longest control message (bytes); anything longer is refused unread.
MAX_CONTROL_BYTES = 65536

#: The most ``(t, occupancy)`` points `Hub` keeps of a live run; past it
#: every other point is dropped (the early history gets coarser, never lost).
HISTORY_POINTS = 20000


def checked_change(config: Any, cmd: str, value: Any) -> Any:
    """The configuration with ``gamma`` or ``alpha`` set to ``value``, or
    ``ValueError`` with the reason.

    The rule is the configuration's own (``config.replace`` validates), plus one
    that only a running engine needs: the floor temperature ``T_G`` must stay a
    finite number (``gamma = 1e308`` passes the configuration's check, but
    ``gamma m g H`` overflows and the run would never move again).
    """
    from granular_clock.errors import UserInputError

    if isinstance(value, int) and not isinstance(value, bool):
        try:
            value = float(value)
        except OverflowError:
            raise ValueError(f"{cmd} must be a finite number, got an integer of "
                             f"{len(str(value))} digits") from None
    try:
        new = config.replace(**{cmd: value})
    except UserInputError as exc:
        raise ValueError(str(exc)) from None
    if cmd == "gamma" and not math.isfinite(new.T_G):
        raise ValueError(f"gamma = {value:g} makes the floor temperature T_G = gamma m g H "
                         f"= {new.T_G:g}: it must be a finite number")
    return new


#: A disc at the floor's thermal speed must take at least this many steps of the
#: simulated clock (its ``math.ulp`` at the present time) to cross its own
#: diameter; below it the clock no longer moves between events.
CLOCK_STEPS = 2.0 ** 20


def check_resolvable(config: Any, time: float) -> None:
    """``ValueError`` unless the engine's clock at ``time`` can still resolve the
    motion at the floor temperature of ``config``.

    The lightest species at ``sqrt(T_G / m)`` crosses the smallest diameter in
    ``tau``; when ``tau`` is under `CLOCK_STEPS` steps of the clock
    (``math.ulp(max(time, 1))``), ``t + dt == t`` and the run stops moving for
    good (``gamma = 1e300`` at ``H = 40``: ``tau ~ 1e-151``), even after ``gamma``
    is set back, since the discs keep their speeds.  The bound follows from the
    clock's float64 resolution, not from a physical limit on ``gamma``.
    """
    mass = min(s.mass for s in config.species)
    diameter = min(s.diameter for s in config.species)
    speed = math.sqrt(config.T_G / mass)
    tau = diameter / speed if speed > 0 else math.inf
    step = math.ulp(max(abs(time), 1.0))
    if not tau >= CLOCK_STEPS * step:
        raise ValueError(
            f"gamma = {config.gamma:g}: a disc at the floor's speed sqrt(T_G/m) = {speed:.3g} "
            f"crosses its diameter in {tau:.3g}, which the clock at t = {time:.6g} cannot "
            f"resolve (it needs >= {CLOCK_STEPS * step:.3g}): the run would stop moving")
    # and a floor so cold that the heaviest disc it sends off lands again within the
    # clock's resolution: it bounces on the spot (gamma = 1e-100)
    slow = math.sqrt(config.T_G / max(s.mass for s in config.species))
    bounce = 2.0 * slow / config.g if config.g > 0 else math.inf
    if config.floor == "thermal" and not bounce >= CLOCK_STEPS * step:
        raise ValueError(
            f"gamma = {config.gamma:g}: a disc leaving the floor at sqrt(T_G/m) = {slow:.3g} "
            f"lands again after {bounce:.3g}, which the clock at t = {time:.6g} cannot "
            f"resolve (it needs >= {CLOCK_STEPS * step:.3g}): the run would stop moving")


def check_control(message: Any, config: Any) -> dict[str, Any]:
    """The command in a control message, or ``ValueError`` saying what is wrong.

    ``config`` is the run's configuration: ``gamma`` and ``alpha`` are checked by
    `checked_change` against it.
    """
    if not isinstance(message, dict) or not isinstance(message.get("cmd"), str):
        raise ValueError('a control message is a JSON object {"cmd": NAME, "value": ...}')
    cmd = message["cmd"]
    if cmd not in CONTROLS:
        raise ValueError(f"unknown control {cmd[:40]!r}; known: {', '.join(CONTROLS)}")
    rule = CONTROLS[cmd]
    if rule is None:
        return {"cmd": cmd}
    value = message.get("value")
    if isinstance(value, str) and value.strip().lower() in ("inf", "infinity", "max"):
        value = math.inf
    if rule == "config":
        return {"cmd": cmd, "value": getattr(checked_change(config, cmd, value), cmd)}
    assert isinstance(rule, tuple)
    low, high, allowed = rule
    shown = value if not isinstance(value, str | list | dict) else str(value)[:40]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{cmd} must be {allowed}, got {shown!r}")
    try:
        value = float(value)
    except OverflowError:
        raise ValueError(f"{cmd} must be {allowed}, got an integer too large") from None
    exclusive_low = cmd == "speed"
    if math.isnan(value) or value < low or (exclusive_low and value == low) or value > high \
            or (not math.isfinite(value) and cmd != "speed"):
        raise ValueError(f"{cmd} must be {allowed}, got {value:g}")
    return {"cmd": cmd, "value": value}


def allowed_hosts(host: str, port: int) -> frozenset[str]:
    """The ``Host`` header values a server on ``host:port`` answers to."""
    names = set(LOOPBACK_NAMES)
    if host in WILDCARD_HOSTS:
        names.add(host or "0.0.0.0")
        try:
            for name in (socket.gethostname(), socket.getfqdn()):
                names.add(name)
                names.update(socket.gethostbyname_ex(name)[2])
        except OSError:
            pass
    else:
        names.add(f"[{host}]" if ":" in host else host)
    return frozenset(f"{name.lower()}:{port}" for name in names)


def is_loopback(host: str) -> bool:
    """Whether ``--host`` serves this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def encode_positions(x: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(x, dtype="<f4").tobytes()).decode("ascii")


def _finite_json(data: Any) -> str:
    """JSON without the non-standard Infinity/NaN: infinities become the strings
    ``"inf"``/``"-inf"``, NaN becomes null."""
    def clean(value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [clean(v) for v in value]
        return value

    return json.dumps(clean(data))


class Hub:
    """The latest frame, the viewers waiting for the next one, and the history
    (time, occupancy, temperatures) of the frames published in this run."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.frame: str | None = None
        self.seq = 0
        self.closed = False
        self.viewers = 0
        self.history: dict[str, list[Any]] = {"t": [], "occupancy": [], "temperature": []}

    def publish(self, frame: dict[str, Any]) -> None:
        frame = dict(frame)
        for key in ("x", "y"):
            if key in frame:
                frame[key] = encode_positions(frame[key])
        text = _finite_json(frame)
        with self.cond:
            self.frame = text
            self.seq += 1
            self._remember(frame)
            self.cond.notify_all()

    def _remember(self, frame: dict[str, Any]) -> None:
        if "t" not in frame or "occupancy" not in frame:
            return
        history = self.history
        t = float(frame["t"])
        if history["t"] and t < history["t"][-1]:  # a reset: a new run from t = 0
            for values in history.values():
                values.clear()
        if history["t"] and t == history["t"][-1]:  # paused: the same point again
            return
        history["t"].append(t)
        history["occupancy"].append(frame["occupancy"])
        history["temperature"].append(frame.get("temperature"))
        if len(history["t"]) > HISTORY_POINTS:
            for key, values in history.items():
                history[key] = values[::2] if len(values) % 2 else values[::2] + values[-1:]

    def series(self) -> dict[str, Any]:
        with self.cond:
            return {key: list(values) for key, values in self.history.items()}

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()


class LiveServer(ThreadingHTTPServer):
    """The HTTP server; ``backend`` answers controls and (view) frames.

    ``config`` is the run's configuration (the controls are checked against it);
    ``token`` the secret every request but the page must carry; ``url`` the
    page's address with it.
    """

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, port: int, backend: Any, info: dict[str, Any],
                 host: str = "127.0.0.1", config: Any = None) -> None:
        if ":" in host.strip("[]"):  # an IPv6 address (::1, ::): a socket of that family
            self.address_family = socket.AF_INET6
            host = host.strip("[]")
        super().__init__((host, port), _Handler)
        self.backend = backend
        self.info = info
        self.config = config
        self.hub = Hub()
        self.token = secrets.token_urlsafe(24)
        self.host = host
        self.hosts = allowed_hosts(host, self.server_address[1])

    @property
    def base_url(self) -> str:
        """``http://HOST:PORT/``, without the token."""
        host, port = self.server_address[:2]
        if isinstance(host, bytes):  # typeshed allows bytes; an AF_INET server has str
            host = host.decode()
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{port}/"

    @property
    def url(self) -> str:
        """The page's address, with the token the page needs."""
        return f"{self.base_url}?token={self.token}"


def _moved(hub: Hub, seen: int) -> bool:
    """Whether the hub has a frame after ``seen``, or closed."""
    return bool(hub.closed or hub.seq != seen)


def page() -> bytes:
    return resources.files("granular_clock.live").joinpath("page.html").read_bytes()


class Refused(Exception):
    """A request the server will not answer: its HTTP status and the reason."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status


class _Handler(BaseHTTPRequestHandler):
    server: LiveServer
    #: Seconds a connection may stay silent (a body shorter than its
    #: Content-Length, a viewer that stopped reading) before it is dropped.
    timeout = 30

    def log_message(self, format: str, *args: Any) -> None:  # quiet
        pass

    def _send(self, status: int, body: bytes, kind: str = "application/json") -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, data: Any) -> None:
        self._send(status, _finite_json(data).encode())

    def _refuse(self, status: int, message: str) -> None:
        self._json(status, {"ok": False, "message": message[:300]})

    def _check_caller(self, url: Any, *, needs_token: bool) -> None:
        """Raise `Refused` unless the request names this server in ``Host``,
        comes from no foreign ``Origin`` and (where needed) carries the token."""
        host = (self.headers.get("Host") or "").strip().lower()
        if host not in self.server.hosts:
            raise Refused(HTTPStatus.FORBIDDEN,
                          f"this server does not answer to Host {host[:60]!r}")
        origin = self.headers.get("Origin")
        if origin is not None and origin.strip().lower() not in {
                f"http://{name}" for name in self.server.hosts}:
            raise Refused(HTTPStatus.FORBIDDEN,
                          f"requests from another site ({origin[:60]!r}) are refused")
        if needs_token:
            given = self.headers.get("X-Token") or parse_qs(url.query).get("token", [""])[0]
            if not hmac.compare_digest(given.encode("utf-8", "replace"),
                                       self.server.token.encode()):
                raise Refused(HTTPStatus.FORBIDDEN,
                              "a token is needed: open the address the terminal printed "
                              "(http://.../?token=...)")

    def do_GET(self) -> None:
        url = urlparse(self.path)
        try:
            self._check_caller(url, needs_token=url.path != "/")
            if url.path == "/":
                self._send(200, page(), "text/html; charset=utf-8")
            elif url.path == "/info":
                self._json(200, self.server.info)
            elif url.path == "/stream":
                self._stream()
            elif url.path == "/frame":
                if self.server.info.get("mode") != "view":
                    raise Refused(HTTPStatus.NOT_FOUND, "/frame is for view (a run file's "
                                  "snapshots); a live run's frames come on /stream")
                try:
                    index = int(parse_qs(url.query).get("i", ["0"])[0])
                except ValueError:
                    raise Refused(HTTPStatus.BAD_REQUEST,
                                  "/frame?i=K needs an integer K") from None
                self._json(200, self.server.backend.frame(index))
            elif url.path == "/series":
                if self.server.info.get("mode") == "view":
                    self._json(200, self.server.backend.series())
                else:
                    self._json(200, self.server.hub.series())
            else:
                raise Refused(HTTPStatus.NOT_FOUND, f"no such page {url.path[:60]}")
        except (BrokenPipeError, ConnectionResetError):
            pass
        except Refused as exc:
            self._refuse(exc.status, str(exc))
        except (ValueError, IndexError, KeyError) as exc:
            self._refuse(HTTPStatus.BAD_REQUEST, str(exc))
        except Exception as exc:  # never a traceback in the server: say what failed
            self._refuse(HTTPStatus.INTERNAL_SERVER_ERROR,
                         f"{url.path[:60]} failed: {type(exc).__name__}: {exc}")

    def do_POST(self) -> None:
        url = urlparse(self.path)
        try:
            self._check_caller(url, needs_token=True)
            if url.path != "/control":
                raise Refused(HTTPStatus.NOT_FOUND, "controls go to /control")
            command = check_control(self._message(), self.server.config)
            reply = self.server.backend.control(command)
            self._json(200 if reply["ok"] else HTTPStatus.BAD_REQUEST, reply)
        except (BrokenPipeError, ConnectionResetError):
            pass
        except Refused as exc:
            self._refuse(exc.status, str(exc))
        except ValueError as exc:
            self._refuse(HTTPStatus.BAD_REQUEST, str(exc))
        except Exception as exc:  # never a traceback in the server: say what failed
            self._refuse(HTTPStatus.INTERNAL_SERVER_ERROR,
                         f"the control failed: {type(exc).__name__}: {exc}")

    def _message(self) -> Any:
        """The JSON body of a control (``ValueError`` if it is not one)."""
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            raise ValueError("Content-Length must be an integer") from None
        if length < 0:
            raise ValueError("Content-Length must be >= 0")
        if length > MAX_CONTROL_BYTES:
            self.close_connection = True  # the body is not read
            raise ValueError(f"control message too long ({length} bytes; at most "
                             f"{MAX_CONTROL_BYTES})")
        body = self.rfile.read(length)
        try:
            return json.loads(body.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise ValueError(f"a control message must be JSON, got {body[:60]!r}") from None
        except RecursionError:
            raise ValueError("a control message must be JSON nested a few levels deep, "
                             "not thousands") from None

    def _stream(self) -> None:
        hub = self.server.hub
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        seen = 0  # hub.seq counts frames from 1: wait for the first one
        with hub.cond:
            hub.viewers += 1
        try:
            while True:
                with hub.cond:
                    hub.cond.wait_for(functools.partial(_moved, hub, seen), timeout=1.0)
                    if hub.closed:
                        return
                    frame, new = hub.frame, hub.seq
                if frame is None or new == seen:
                    self.wfile.write(b": keep-alive\n\n")
                else:
                    self.wfile.write(b"data: " + frame.encode() + b"\n\n")
                    seen = new
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError, OSError):
            return  # the viewer went away; the run goes on
        finally:
            with hub.cond:
                hub.viewers -= 1


def serve_in_thread(server: LiveServer) -> threading.Thread:
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1},
                              daemon=True)
    thread.start()
    return thread


def wait_forever() -> None:
    while True:
        time.sleep(3600)
