"""The live view from Python (Jupyter): LiveView serves the page and takes controls,
without a browser."""

import json
import urllib.request

import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.io import read_run
from granular_clock.live.commands import LiveView


def test_live_view_in_a_notebook_serves_frames_and_takes_controls(tmp_path):
    config = SimulationConfig(species=(Species("small", 60, 1.0), Species("big", 12, 4.0)),
                              W=40.0, H=40.0, sample_interval=1.0, seed=2)
    view = LiveView(config, out=tmp_path / "nb.h5")
    try:
        assert view.url in view._repr_html_() and "<iframe" in view._repr_html_()
        info = json.loads(urllib.request.urlopen(f"{view.base_url}info?token={view.token}",
                                                 timeout=30).read())
        assert info["mode"] == "live" and len(info["diameter"]) == 72
        reply = view.control("gamma", 0.42)
        assert reply["ok"], reply
        with pytest.raises(ValueError, match="alpha must be"):
            view.control("alpha", 2.0)
        with urllib.request.urlopen(f"{view.base_url}stream?token={view.token}",
                                    timeout=60) as stream:
            for _ in range(600):
                line = stream.readline()
                if line.startswith(b"data: "):
                    frame = json.loads(line[6:])
                    if frame["gamma"] == 0.42:
                        break
            assert frame["gamma"] == 0.42 and frame["t"] >= 0
    finally:
        path = view.stop()
    run = read_run(path)
    assert run.complete
    assert [h["value"] for h in run.attrs["history"] if h["action"] == "change"] == [0.42]
