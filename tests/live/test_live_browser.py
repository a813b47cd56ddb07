"""Issue 12: the live view, driven in a real headless Chromium (Selenium).

The server runs as ``granular-clock live`` in a child process, on a port the
system chooses; the tests read its address (with the server's token) from its
first line, open that page in the browser and send their own requests with
the token (:func:`_route`).  Where Chromium
or its driver is missing the tests are skipped with the reason printed (``make
test`` says so); with ``GRANULAR_CLOCK_REQUIRE_BROWSER=1`` (``.ci/run``) a missing
browser is a failure instead.  Screenshots go to ``test-artifacts/`` at the top of
the repository.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import time
import urllib.request
from pathlib import Path

import pytest
from live_processes import start, stderr_of

from granular_clock.io import read_run

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"
FLAGS = ["--n-small", "120", "--n-big", "24", "--size-ratio", "4", "--W", "60", "--H", "50",
         "--seed", "3", "--sample-interval", "1", "--checkpoint-interval", "5"]


def _browser_missing() -> str | None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed"
    for program in ("chromedriver", "chromium"):
        if shutil.which(program) is None:
            return f"{program} is not installed (Debian: apt-get install chromium chromium-driver)"
    return None


missing = _browser_missing()
if missing is not None:
    if os.environ.get("GRANULAR_CLOCK_REQUIRE_BROWSER"):
        raise RuntimeError(f"the live-view tests need a browser: {missing}")
    pytest.skip(f"live view browser tests skipped: {missing}", allow_module_level=True)


def _route(url: str, route: str) -> str:
    """The address of a route of the server whose page is ``url`` (with its token)."""
    base, _, query = url.partition("?")
    return f"{base}{route}?{query}"


@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                 "--window-size=1300,900", "--disable-gpu"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    driver.set_script_timeout(30)
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("live")
    proc, url = start(tmp, "live", *FLAGS, "--out", "live.h5", "--quiet")
    yield proc, url, tmp / "live.h5"
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)


def _wait(driver, script: str, timeout: float = 60.0):
    """Poll a JavaScript expression until it is truthy (the condition, not the
    clock, decides; the timeout only guards against a hung page)."""
    start = time.time()
    while time.time() - start < timeout:
        value = driver.execute_script(f"return {script}")
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {script}")


def _first_frame(stream) -> bytes:
    """The first frame of an event stream (keep-alive comments come while the
    worker starts)."""
    for _ in range(600):
        line = stream.readline()
        if line.startswith(b"data: "):
            return line
    raise AssertionError("no frame in the stream")


def _post(url: str, body: bytes) -> tuple[int, dict]:
    request = urllib.request.Request(_route(url, "control"), data=body, method="POST")
    try:
        with urllib.request.urlopen(request, timeout=30) as reply:
            return reply.status, json.loads(reply.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_the_page_draws_frames_plots_and_obeys_the_controls(browser, server):
    proc, url, path = server
    browser.get(url)
    _wait(browser, "window.live && window.live.frames > 2")
    first = browser.execute_script("return document.getElementById('box').toDataURL()")
    t0 = browser.execute_script("return window.live.last.t")
    _wait(browser, f"window.live.last.t > {t0}")
    assert browser.execute_script(
        "return document.getElementById('box').toDataURL()") != first  # the discs moved
    n = browser.execute_script("return window.live.points.length")
    _wait(browser, f"window.live.points.length > {n + 3}")  # the occupancy plot grows

    # gamma from the page: the engine's value changes, and the saved run records it
    field = browser.find_element("id", "gamma-input")
    field.clear()
    field.send_keys("0.37")
    browser.find_element("id", "gamma-set").click()
    _wait(browser, "window.live.last.gamma === 0.37")
    browser.find_element("id", "save").click()
    _wait(browser, "window.live.messages.some(m => m.text.startsWith('saved'))")
    saved = read_run(path)
    changes = [h for h in saved.attrs["history"] if h["action"] == "change"]
    assert changes and changes[-1]["set"] == "gamma" and changes[-1]["value"] == 0.37

    # pause stops the simulated clock; resume restarts it
    browser.find_element("id", "pause").click()
    _wait(browser, "window.live.last.paused === true")
    paused_at = browser.execute_script("return window.live.last.t")
    time.sleep(1.0)
    assert browser.execute_script("return window.live.last.t") == paused_at
    browser.find_element("id", "resume").click()
    _wait(browser, f"window.live.last.t > {paused_at}")
    ARTIFACTS.mkdir(exist_ok=True)
    assert browser.save_screenshot(str(ARTIFACTS / "live-view.png"))


def test_the_plot_has_a_legend_a_time_axis_and_the_history_so_far(browser, server):
    proc, url, path = server
    with urllib.request.urlopen(_route(url, "stream"), timeout=30) as stream:
        _first_frame(stream)  # the run is going
    for _ in range(600):  # wait until the server has a few frames of history
        with urllib.request.urlopen(_route(url, "series"), timeout=30) as reply:
            if len(json.loads(reply.read())["t"]) > 3:
                break
        time.sleep(0.1)
    browser.get(url)  # a page opened now starts with the run so far
    _wait(browser, "window.live && window.live.frames > 1")
    assert browser.execute_script("return window.live.history") > 3
    assert browser.execute_script("return window.live.points.length") > 3
    assert browser.execute_script("return window.live.legend") == [
        "small, compartment 0", "big, compartment 0"]
    axes = browser.execute_script("return window.live.axes")
    assert axes["x"] == "simulated time t" and axes["ticks"] >= 2


def test_the_page_without_the_token_says_what_is_missing(browser, server):
    proc, url, path = server
    browser.get(url.partition("?")[0])
    _wait(browser, "document.getElementById('status').textContent.includes('token')")
    assert browser.execute_script("return window.live.frames") == 0


def test_bad_controls_are_refused_on_the_page_and_the_run_goes_on(browser, server):
    proc, url, path = server
    browser.get(url)
    _wait(browser, "window.live && window.live.frames > 1")
    browser.execute_script("window.sendRaw('{not json')")
    _wait(browser, "window.live.messages.some(m => !m.ok && m.text.includes('must be JSON'))")
    field = browser.find_element("id", "gamma-input")
    field.clear()
    field.send_keys("-1")
    browser.find_element("id", "gamma-set").click()
    _wait(browser, "window.live.messages.some(m => !m.ok && m.text.includes('gamma must be'))")
    assert "gamma must be" in browser.find_element("id", "status").text
    status, reply = _post(url, b'{"cmd": "alpha", "value": 1.5}')
    assert status == 400 and not reply["ok"] and "alpha must be" in reply["message"]
    status, reply = _post(url, b'{"cmd": "launch"}')
    assert status == 400 and "unknown control" in reply["message"]
    t = browser.execute_script("return window.live.last.t")
    _wait(browser, f"window.live.last.t > {t}")  # still running
    assert proc.poll() is None


def test_a_second_viewer_and_a_viewer_leaving_mid_stream(browser, server):
    proc, url, path = server
    # a raw viewer that reads one frame and then goes away mid-stream
    with urllib.request.urlopen(_route(url, "stream"), timeout=30) as stream:
        _first_frame(stream)
    browser.get(url)
    _wait(browser, "window.live && window.live.frames > 1")
    browser.execute_script("window.open(arguments[0], 'second')", url)
    browser.switch_to.window("second")
    _wait(browser, "window.live && window.live.frames > 2")
    browser.close()
    browser.switch_to.window(browser.window_handles[0])
    t = browser.execute_script("return window.live.last.t")
    _wait(browser, f"window.live.last.t > {t}")
    assert proc.poll() is None


def test_ctrl_c_stops_the_server_and_leaves_the_run_file_complete(tmp_path):
    proc, url = start(tmp_path, "live", *FLAGS, "--out", "stop.h5", "--quiet")
    with urllib.request.urlopen(_route(url, "stream"), timeout=30) as stream:
        _first_frame(stream)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 0, stderr_of(tmp_path)
    run = read_run(tmp_path / "stop.h5")
    assert run.complete and run.attrs["stopped_by"] == "request"
    assert run.n_samples > 0


def test_view_replays_a_file_with_a_time_slider(browser, tmp_path):
    from granular_clock.cli import main

    path = tmp_path / "run.h5"
    assert main(["simulate", *FLAGS, "--duration", "20", "--snapshot-interval", "2",
                 "--quiet", "--out", str(path)]) == 0
    proc, url = start(tmp_path, "view", str(path))
    try:
        browser.get(url)
        _wait(browser, "window.live && window.live.frames >= 1 && window.live.series >= 1")
        assert browser.execute_script("return window.live.points.length") == 21
        first = browser.execute_script("return document.getElementById('box').toDataURL()")
        browser.execute_script(
            "const s = document.getElementById('slider'); s.value = 8;"
            "s.dispatchEvent(new Event('input'))")
        _wait(browser, "window.live.last.index === 8")
        assert browser.execute_script("return window.live.last.t") == 16.0
        assert browser.execute_script(
            "return document.getElementById('box').toDataURL()") != first
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)


def test_view_of_a_file_still_being_written_grows_on_the_page(browser, server, tmp_path):
    proc, url, path = server  # the live run writes path
    with urllib.request.urlopen(_route(url, "stream"), timeout=30) as stream:
        _first_frame(stream)
    viewer, view_url = start(tmp_path, "view", str(path))
    try:
        browser.get(view_url)
        _wait(browser, "window.live && window.live.series >= 1")
        n = browser.execute_script("return window.live.points.length")
        _wait(browser, f"window.live.points.length > {n}", timeout=120)  # read again
    finally:
        viewer.send_signal(signal.SIGINT)
        viewer.wait(timeout=60)
    assert "Traceback" not in stderr_of(tmp_path)

