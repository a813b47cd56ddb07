"""``docs/tutorial.py`` (the jupytext tutorial) runs from start to end on a short run
and each of its steps writes what it says; ``docs/tutorial.md`` (its rendering by
``docs/render_tutorial.py``) holds every cell of the script verbatim."""

from __future__ import annotations

import math
import re
import runpy
from pathlib import Path

import matplotlib
import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
TUTORIAL = DOCS / "tutorial.py"
PAGE = DOCS / "tutorial.md"
RENDER = runpy.run_path(str(DOCS / "render_tutorial.py"))
#: Simulated time of the short run, a few seconds of engine time: every step runs
#: and the fit's parameters are inside their bounds, with large errors (at 200 the
#: fit still runs but pins A at its upper bound and lam_sim at its lower one).
SHORT = "1500"


def test_the_tutorial_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("GRANULAR_CLOCK_TUTORIAL_DURATION", SHORT)
    monkeypatch.setenv("GRANULAR_CLOCK_TUTORIAL_FIGURES", str(tmp_path / "figures"))
    backend = matplotlib.get_backend()
    runpy.run_path(str(TUTORIAL), run_name="__main__")
    out = capsys.readouterr().out
    written = tmp_path / "runs" / "tutorial"
    for name in ("run.h5", "energy.h5", "run.xyz"):
        assert (written / name).stat().st_size > 0, name
    for name in ("n_left", "snapshot", "rates", "models"):  # watch, fit, model
        assert (tmp_path / "figures" / f"tutorial_{name}.png").stat().st_size > 0, name
    assert "500 + 100 discs" in out  # the default box
    assert re.search(r"^regime: \S", out, re.M)  # analyse
    assert re.search(r"^  small discs: mean 0\.\d+, period ", out, re.M)
    for key in ("A", "R", "k0", "beta", "lam"):  # the fit's parameters, finite
        value = re.search(rf"^  {key}\s+= (\S+)", out, re.M)
        assert value and math.isfinite(float(value.group(1))), key
    assert re.search(r"^model cycle: periodic = (True|False)", out, re.M)
    assert re.search(r"^model trajectory: \d+ samples", out, re.M)
    assert re.search(r"^law selected: \w+; Markov model regime: \S", out, re.M)
    assert "m*g*sigma1" in out
    assert "t = 25" in out and "t = 50" in out  # the action, every 25 time units
    assert matplotlib.get_backend() == backend


def test_the_page_is_in_step_with_the_script():
    missing = RENDER["missing_cells"](TUTORIAL.read_text(), PAGE.read_text())
    assert not missing, "docs/tutorial.md is stale: run make tutorial"
    for figure in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", PAGE.read_text()):
        assert (DOCS / figure).is_file(), figure


@pytest.mark.parametrize("edit", ["a code cell changed", "a code cell added",
                                  "a markdown cell changed"])
def test_a_stale_page_is_seen(edit):
    script = TUTORIAL.read_text()
    if edit == "a code cell changed":
        script = script.replace("seed=1)", "seed=2)", 1)
    elif edit == "a markdown cell changed":
        script = script.replace("## Watch the clock", "## Watch the clock tick", 1)
    else:
        script += '\n# %%\nprint("one more step")\n'
    assert script != TUTORIAL.read_text()
    assert RENDER["missing_cells"](script, PAGE.read_text())


def test_parse_cells():
    text = ("# ---\n# jupyter:\n#   x: 1\n# ---\n\n# %% [markdown]\n# # Title\n#\n# Words.\n\n"
            "# %%\nx = 1\n\n# a comment\ny = 2\n\n")
    assert RENDER["parse_cells"](text) == [("markdown", "# Title\n\nWords."),
                                           ("code", "x = 1\n\n# a comment\ny = 2")]
