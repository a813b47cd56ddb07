"""``docs/tutorial.py`` (the jupytext tutorial) runs from start to end and writes
what it says, on its short runs."""

from __future__ import annotations

import runpy
from pathlib import Path

import matplotlib

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.py"


def test_the_tutorial_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    backend = matplotlib.get_backend()
    runpy.run_path(str(TUTORIAL), run_name="__main__")
    out = capsys.readouterr().out
    written = tmp_path / "runs" / "tutorial"
    for name in ("run.h5", "energy.h5", "n_left.png", "run.xyz"):
        assert (written / name).stat().st_size > 0, name
    assert "regime:" in out and "m*g*sigma1" in out
    assert "t = 25" in out and "t = 50" in out  # the action, every 25 time units
    assert matplotlib.get_backend() == backend
