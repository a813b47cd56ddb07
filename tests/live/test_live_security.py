"""Who may talk to the live view's server, and what it answers to anything.

The issue "Seams that leak": a foreign ``Origin`` could send controls, the
``Host`` header was not checked (DNS rebinding), no token was needed, ``gamma =
1e308`` froze the run, malformed requests gave tracebacks in the server, a
reset replaced an existing ``live-1.h5`` and the exit message named the first
file, ``view`` of a growing file never updated.  The server runs in this
process (:class:`~granular_clock.live.commands.LiveView`, one for the module) or
as ``granular-clock live`` in a child process; no browser is needed.
"""

from __future__ import annotations

import http.client
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from datetime import timedelta
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from live_processes import start, stderr_of

from granular_clock.config import SimulationConfig, Species
from granular_clock.live.commands import LiveView, ViewBackend

FLAGS = ["--n-small", "120", "--n-big", "24", "--size-ratio", "4", "--W", "60", "--H", "50",
         "--seed", "3", "--sample-interval", "1", "--checkpoint-interval", "5"]
CONTROL_NAMES = ["pause", "resume", "save", "reset", "gamma", "alpha", "speed",
                 "floor_amplitude", "floor_frequency"]


def _parts(url: str) -> tuple[str, int, str]:
    """Host, port and token (empty if none) of a page address."""
    u = urlparse(url)
    return u.hostname or "", u.port or 80, parse_qs(u.query).get("token", [""])[0]


def _request(url: str, method: str, route: str, body: bytes | None = None,
             headers: dict[str, str] | None = None, token: bool = True,
             read: bool = True) -> tuple[int, dict]:
    """One request to the server of page address ``url``; the status and the
    JSON answer (every answer but the page and the stream is JSON)."""
    host, port, tok = _parts(url)
    path = route + (("&" if "?" in route else "?") + f"token={tok}" if token and tok else "")
    conn = http.client.HTTPConnection(host, port, timeout=30)
    try:
        conn.putrequest(method, path, skip_host="Host" in (headers or {}))
        for key, value in (headers or {}).items():
            conn.putheader(key, value)
        if body is not None:
            conn.putheader("Content-Length", str(len(body)))
        conn.endheaders(body)
        reply = conn.getresponse()
        if not read or reply.getheader("Content-Type", "").startswith("text/event-stream"):
            return reply.status, {}  # the page, or a stream that never ends
        return reply.status, json.loads(reply.read())
    finally:
        conn.close()


@pytest.fixture(scope="module")
def view(tmp_path_factory):
    folder = tmp_path_factory.mktemp("security")
    config = SimulationConfig(species=(Species("small", 60, 1.0), Species("big", 12, 4.0)),
                              W=40.0, H=40.0, sample_interval=1.0, checkpoint_interval=0.5,
                              seed=2)
    lv = LiveView(config, out=folder / "nb.h5")
    lv.folder = folder
    _first_frame(lv)
    yield lv
    lv.stop()


def _first_frame(lv) -> dict:
    return _stream_frame(lv.url)


def _assert_the_clock_moves(lv) -> None:
    """The simulated time of the stream's frames grows (the run was not frozen)."""
    t = _first_frame(lv)["t"]
    for _ in range(2000):
        if _first_frame(lv)["t"] > t:
            return
    raise AssertionError("the simulated clock stopped")


# -- item 8: controls from another site ------------------------------------------------
def test_a_control_from_another_sites_page_is_refused(view):
    status, reply = _request(view.url, "POST", "/control",
                             b'{"cmd": "gamma", "value": 0.1}',
                             {"Origin": "http://evil.example", "Content-Type": "text/plain"})
    assert status == 403 and reply["ok"] is False and "another site" in reply["message"]
    assert _first_frame(view)["gamma"] != 0.1
    # the page's own origin is welcome
    host, port, _ = _parts(view.url)
    status, reply = _request(view.url, "POST", "/control", b'{"cmd": "resume"}',
                             {"Origin": f"http://{host}:{port}"})
    assert status == 200 and reply["ok"], reply


# -- item 9: Host header, token ----------------------------------------------------------
@pytest.mark.parametrize("route", ["/info", "/stream", "/series", "/"])
def test_a_request_naming_another_host_is_refused(view, route):
    _, port, _ = _parts(view.url)
    status, reply = _request(view.url, "GET", route,
                             headers={"Host": f"rebound.evil.example:{port}"})
    assert status == 403 and reply["ok"] is False and "Host" in reply["message"]
    status, reply = _request(view.url, "POST", "/control", b'{"cmd": "resume"}',
                             headers={"Host": f"rebound.evil.example:{port}"})
    assert status == 403 and reply["ok"] is False


def test_the_loopback_names_are_answered(view):
    _, port, _ = _parts(view.url)
    for name in ("127.0.0.1", "localhost", "[::1]"):
        status, reply = _request(view.url, "GET", "/info", headers={"Host": f"{name}:{port}"})
        assert status == 200 and reply["mode"] == "live", (name, reply)


@pytest.mark.parametrize("route", ["/info", "/stream", "/series", "/frame?i=0"])
def test_data_routes_need_the_token_of_this_server(view, route):
    status, reply = _request(view.url, "GET", route, token=False)
    assert status == 403 and "token" in reply["message"]
    sep = "&" if "?" in route else "?"
    status, reply = _request(view.url, "GET", route + sep + "token=guessed", token=False)
    assert status == 403 and "token" in reply["message"]


def test_controls_need_the_token_and_the_page_does_not(view):
    status, reply = _request(view.url, "POST", "/control", b'{"cmd": "pause"}', token=False)
    assert status == 403 and reply["ok"] is False and "token" in reply["message"]
    status, _ = _request(view.url, "GET", "/", token=False, read=False)
    assert status == 200
    assert view.token and f"token={view.token}" in view.url
    assert view.url in view._repr_html_()


# -- item 10: control values the configuration (or the floor) refuses --------------------
@pytest.mark.parametrize("body, words", [
    (b'{"cmd": "gamma", "value": 1e308}', "floor temperature"),
    (b'{"cmd": "gamma", "value": 1e400}', "gamma must be"),
    (b'{"cmd": "gamma", "value": "inf"}', "gamma must be"),
    (b'{"cmd": "gamma", "value": 0}', "gamma must be"),
    (b'{"cmd": "alpha", "value": 0}', "alpha must be"),
    (b'{"cmd": "alpha", "value": 1.0000001}', "alpha must be"),
    (b'{"cmd": "gamma", "value": 1' + b"0" * 400 + b"}", "gamma must be"),
])
def test_a_control_value_the_run_cannot_take_is_refused(view, body, words):
    status, reply = _request(view.url, "POST", "/control", body)
    assert status == 400 and reply["ok"] is False and words in reply["message"], reply
    message = json.loads(body)
    with pytest.raises(ValueError, match="gamma|alpha"):
        view.control(message["cmd"], message["value"])


def test_the_run_goes_on_after_a_refused_gamma(view):
    _request(view.url, "POST", "/control", b'{"cmd": "gamma", "value": 1e308}')
    assert view.control("resume")["ok"]
    _assert_the_clock_moves(view)


def test_a_gamma_whose_speeds_the_clock_cannot_resolve_is_refused(view):
    # gamma = 1e300 has a finite floor temperature, but a disc at that floor's
    # speed crosses its diameter in ~1e-151: the clock would never move again
    assert view.control("resume")["ok"]
    status, reply = _request(view.url, "POST", "/control", b'{"cmd": "gamma", "value": 1e300}')
    # refused by the configuration's own check (a flight time below the clock's
    # resolution: "could not advance") or, past it, by the live view's ("resolve")
    message = reply["message"]
    assert status == 400 and reply["ok"] is False, reply
    assert "resolve" in message or "could not advance" in message, reply
    _assert_the_clock_moves(view)
    assert view.control("gamma", 0.58)["ok"]


# -- item 12: clean answers, never a traceback in the server ------------------------------
def test_frame_in_live_mode_is_a_json_404_and_series_the_history(view):
    status, reply = _request(view.url, "GET", "/frame?i=0")
    assert status == 404 and reply["ok"] is False and "/stream" in reply["message"]
    status, series = _request(view.url, "GET", "/series")
    assert status == 200 and len(series["t"]) >= 1
    assert len(series["occupancy"]) == len(series["t"])
    assert len(series["occupancy"][0]) == 2  # [species][compartment]


@pytest.mark.parametrize("body", [b"[" * 60000, b'{"a":' * 10000 + b"1" + b"}" * 10000])
def test_a_deeply_nested_control_is_a_clean_400(view, body):
    status, reply = _request(view.url, "POST", "/control", body)
    assert status == 400 and reply["ok"] is False and "nested" in reply["message"]


def test_a_control_body_too_long_is_a_clean_400(view):
    status, reply = _request(view.url, "POST", "/control", b"[" * 100000)
    assert status == 400 and reply["ok"] is False and "too long" in reply["message"]


@pytest.mark.parametrize("length", ["-5", "many", "99999999"])
def test_a_bad_content_length_is_a_clean_400(view, length):
    status, reply = _request(view.url, "POST", "/control", None,
                             headers={"Content-Length": length})
    assert status == 400 and reply["ok"] is False, reply


# -- item 13: view of a file still being written -------------------------------------------
def test_view_reads_a_file_still_being_written_again_when_it_grows(view):
    view.control("resume")
    path = view.folder / "nb.h5"
    backend = ViewBackend(path)
    first = len(backend.series()["t"])
    for _ in range(600):
        if len(backend.series()["t"]) > first:
            break
        time.sleep(0.2)
    else:
        raise AssertionError(f"the view of {path} stayed at {first} samples")
    series = backend.series()
    assert len(series["occupancy"]) == len(series["t"]) > first


# -- the property: any body, a JSON answer ------------------------------------------------------
_values = st.one_of(st.none(), st.booleans(), st.floats(), st.integers(-10**400, 10**400),
                    st.text(max_size=12), st.lists(st.floats(), max_size=3),
                    st.sampled_from(["inf", "Infinity", "max", "nan", "0.5"]))
_json = st.recursive(st.one_of(st.none(), st.booleans(), st.floats(), st.integers(),
                               st.text(max_size=8)),
                     lambda inner: st.one_of(st.lists(inner, max_size=4),
                                             st.dictionaries(st.text(max_size=6), inner,
                                                             max_size=4)),
                     max_leaves=12)
_bodies = st.one_of(
    st.binary(max_size=200),
    _json.map(lambda v: json.dumps(v).encode()),
    st.builds(lambda cmd, value: json.dumps({"cmd": cmd, "value": value}).encode(),
              st.one_of(st.sampled_from(CONTROL_NAMES), st.text(max_size=10)), _values),
    st.builds(lambda cmd: json.dumps({"cmd": cmd}).encode(), st.sampled_from(CONTROL_NAMES)),
)


@settings(max_examples=150, deadline=timedelta(seconds=15), derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(body=_bodies)
def test_any_control_body_gets_a_json_answer_with_ok(view, body):
    status, reply = _request(view.url, "POST", "/control", body,
                             headers={"Content-Type": "text/plain"})
    assert status in (200, 400), (status, reply)
    assert isinstance(reply["ok"], bool) and isinstance(reply["message"], str)
    assert (status == 200) == reply["ok"]


# -- item 4 and 13: a reset never replaces a file, and the file last written is named -------
def _start(tmp_path: Path, *args: str) -> tuple[subprocess.Popen, str]:
    """``granular-clock ARGS`` in a session of its own (Ctrl-C at a terminal goes to
    the whole process group: `_ctrl_c` sends it the same way)."""
    return start(tmp_path, *args, new_session=True)


def _ctrl_c(proc: subprocess.Popen) -> None:
    """SIGINT to the process group of ``proc``, as Ctrl-C at its terminal."""
    os.killpg(proc.pid, signal.SIGINT)



def _stream_frame(url: str) -> dict:
    host, port, tok = _parts(url)
    with urllib.request.urlopen(f"http://{host}:{port}/stream"
                                + (f"?token={tok}" if tok else ""), timeout=120) as stream:
        for _ in range(2000):
            line = stream.readline()
            if line.startswith(b"data: "):
                return json.loads(line[6:])
    raise AssertionError("no frame in the stream")


def test_a_reset_takes_a_free_name_and_the_exit_names_the_last_file(tmp_path):
    (tmp_path / "live-1.h5").write_bytes(b"an earlier run, not to be replaced")
    proc, url = _start(tmp_path, "live", *FLAGS, "--out", "live.h5")
    try:
        _stream_frame(url)
        status, reply = _request(url, "POST", "/control", b'{"cmd": "reset"}')
        assert status == 200 and reply["ok"], reply
        for _ in range(600):
            frame = _stream_frame(url)
            if frame["path"] != "live.h5":
                break
        assert frame["path"] == "live-2.h5"
    finally:
        _ctrl_c(proc)
        assert proc.wait(timeout=120) == 0, stderr_of(tmp_path)
    assert (tmp_path / "live-1.h5").read_bytes() == b"an earlier run, not to be replaced"
    err = stderr_of(tmp_path)
    assert "the run is in live-2.h5" in err and "Traceback" not in err, err


# -- item 12: one line where one line is promised --------------------------------------------
def _one_line_error(result: subprocess.CompletedProcess, words: str) -> None:
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert lines[0].startswith("granular-clock: error:") and words in lines[0], lines


@pytest.mark.parametrize("port", ["70000", "-1"])
def test_live_on_a_port_out_of_range_is_one_line(tmp_path, port):
    result = subprocess.run([sys.executable, "-m", "granular_clock.cli", "live", *FLAGS,
                             "--out", "p.h5", "--port", port], cwd=tmp_path,
                            capture_output=True, text=True, timeout=300)
    _one_line_error(result, "--port")


def test_a_second_live_on_a_file_being_written_is_one_line(tmp_path):
    from granular_clock.io.preflight import OutputLock

    with OutputLock(tmp_path / "busy.h5"):  # this process writes busy.h5
        result = subprocess.run([sys.executable, "-m", "granular_clock.cli", "live", *FLAGS,
                                 "--out", "busy.h5", "--overwrite", "--quiet"], cwd=tmp_path,
                                capture_output=True, text=True, timeout=300)
    _one_line_error(result, "being written by another process")


def test_ctrl_c_while_the_worker_starts_is_a_clean_exit(tmp_path):
    proc, url = _start(tmp_path, "live", *FLAGS, "--out", "early.h5", "--quiet")
    _ctrl_c(proc)  # the address is out; the worker process is starting
    code = proc.wait(timeout=120)
    err = stderr_of(tmp_path)
    assert code in (0, 130) and "Traceback" not in err, err


def test_serving_beyond_loopback_warns(tmp_path):
    proc, url = _start(tmp_path, "live", *FLAGS, "--out", "net.h5", "--host", "0.0.0.0",
                       "--quiet")
    try:
        _, port, token = _parts(url)
        assert token
        for _ in range(200):
            if "warning" in stderr_of(tmp_path):
                break
            time.sleep(0.05)
        assert "warning" in stderr_of(tmp_path) and "network" in stderr_of(tmp_path)
        status, reply = _request(url, "GET", "/info",
                                 headers={"Host": f"somewhere.else.example:{port}"})
        assert status == 403
    finally:
        _ctrl_c(proc)
        proc.wait(timeout=120)
    assert "Traceback" not in stderr_of(tmp_path)


def test_a_gamma_so_small_that_the_floor_bounces_are_unresolved_is_refused(view):
    """gamma = 1e-100 was accepted and froze the run (t stayed put for good): a disc
    the floor sends off at sqrt(T_G/m) ~ 1e-50 lands again within one step of the
    clock."""
    assert view.control("resume")["ok"]
    status, reply = _request(view.url, "POST", "/control", b'{"cmd": "gamma", "value": 1e-100}')
    assert status == 400 and reply["ok"] is False, reply
    assert "lands again" in reply["message"], reply
    _assert_the_clock_moves(view)


def _ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as s:
            s.bind(("::1", 0))
        return True
    except OSError:
        return False


@pytest.mark.skipif(not _ipv6_loopback(), reason="this machine has no IPv6 loopback")
def test_the_ipv6_loopback_is_served():
    """``--host ::1`` was listed among the loopback names but the server was IPv4
    only: "Address family for hostname not supported"."""
    from granular_clock.live.server import LiveServer, serve_in_thread

    server = LiveServer(0, backend=None, info={"mode": "view"}, host="::1")
    serve_in_thread(server)
    try:
        assert server.url.startswith("http://[::1]:"), server.url
        status, reply = _request(server.url, "GET", "/info")
        assert status == 200 and reply["mode"] == "view", reply
    finally:
        server.shutdown()
        server.server_close()
