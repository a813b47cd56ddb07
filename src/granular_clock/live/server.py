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

Every viewer gets every frame the worker publishes while it is connected; a
viewer that closes mid-stream only ends its own stream.
"""

from __future__ import annotations

import base64
import functools
import json
import math
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlparse

import numpy as np

#: Controls the page may send, with the allowed values.
CONTROLS = {
    "pause": None, "resume": None, "save": None, "reset": None,
    "gamma": (0.0, math.inf, "a number > 0 (the energy input T_G / (m g H))"),
    "alpha": (0.0, 1.0, "a number in (0, 1] (the restitution coefficient)"),
    "speed": (0.0, math.inf, "a number > 0 of simulated time per wall second, or inf"),
    "floor_amplitude": (0.0, math.inf, "a number >= 0"),
    "floor_frequency": (0.0, math.inf, "a number >= 0"),
}


def check_control(message: Any) -> dict[str, Any]:
    """The command in a control message, or ``ValueError`` saying what is wrong."""
    if not isinstance(message, dict) or not isinstance(message.get("cmd"), str):
        raise ValueError('a control message is a JSON object {"cmd": NAME, "value": ...}')
    cmd = message["cmd"]
    if cmd not in CONTROLS:
        raise ValueError(f"unknown control {cmd!r}; known: {', '.join(CONTROLS)}")
    rule = CONTROLS[cmd]
    if rule is None:
        return {"cmd": cmd}
    low, high, allowed = rule
    value = message.get("value")
    if isinstance(value, str) and value.strip().lower() in ("inf", "infinity", "max"):
        value = math.inf
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{cmd} must be {allowed}, got {value!r}")
    value = float(value)
    exclusive_low = cmd in ("gamma", "alpha", "speed")
    if math.isnan(value) or value < low or (exclusive_low and value == low) or value > high \
            or (not math.isfinite(value) and cmd != "speed"):
        raise ValueError(f"{cmd} must be {allowed}, got {value:g}")
    return {"cmd": cmd, "value": value}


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
    """The latest frame and the viewers waiting for the next one."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.frame: str | None = None
        self.seq = 0
        self.closed = False
        self.viewers = 0

    def publish(self, frame: dict[str, Any]) -> None:
        frame = dict(frame)
        for key in ("x", "y"):
            if key in frame:
                frame[key] = encode_positions(frame[key])
        text = _finite_json(frame)
        with self.cond:
            self.frame = text
            self.seq += 1
            self.cond.notify_all()

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()


class LiveServer(ThreadingHTTPServer):
    """The HTTP server; ``backend`` answers controls and (view) frames."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, port: int, backend: Any, info: dict[str, Any],
                 host: str = "127.0.0.1") -> None:
        super().__init__((host, port), _Handler)
        self.backend = backend
        self.info = info
        self.hub = Hub()

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        if isinstance(host, bytes):  # typeshed allows bytes; an AF_INET server has str
            host = host.decode()
        return f"http://{host}:{port}/"


def _moved(hub: Hub, seen: int) -> bool:
    """Whether the hub has a frame after ``seen``, or closed."""
    return bool(hub.closed or hub.seq != seen)


def page() -> bytes:
    return resources.files("granular_clock.live").joinpath("page.html").read_bytes()


class _Handler(BaseHTTPRequestHandler):
    server: LiveServer

    def log_message(self, format: str, *args: Any) -> None:  # quiet
        pass

    def _send(self, status: int, body: bytes, kind: str = "application/json") -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, data: Any) -> None:
        self._send(status, _finite_json(data).encode())

    def do_GET(self) -> None:
        url = urlparse(self.path)
        try:
            if url.path == "/":
                self._send(200, page(), "text/html; charset=utf-8")
            elif url.path == "/info":
                self._json(200, self.server.info)
            elif url.path == "/stream":
                self._stream()
            elif url.path == "/frame":
                index = int(parse_qs(url.query).get("i", ["0"])[0])
                self._json(200, self.server.backend.frame(index))
            elif url.path == "/series":
                self._json(200, self.server.backend.series())
            else:
                self._json(404, {"ok": False, "message": f"no such page {url.path}"})
        except (BrokenPipeError, ConnectionResetError):
            pass
        except (ValueError, IndexError, KeyError) as exc:
            self._json(400, {"ok": False, "message": str(exc)})

    def do_POST(self) -> None:
        if urlparse(self.path).path != "/control":
            self._json(404, {"ok": False, "message": "controls go to /control"})
            return
        try:
            length = int(self.headers.get("Content-Length") or 0)
            if length > 65536:
                raise ValueError("control message too long")
            body = self.rfile.read(length)
            try:
                message = json.loads(body.decode("utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError):
                raise ValueError(f"a control message must be JSON, got {body[:60]!r}") from None
            command = check_control(message)
        except ValueError as exc:
            self._json(HTTPStatus.BAD_REQUEST, {"ok": False, "message": str(exc)})
            return
        reply = self.server.backend.control(command)
        self._json(200 if reply["ok"] else HTTPStatus.BAD_REQUEST, reply)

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
