"""The other outputs and inputs of issue 11 (cases 5 and 8): export and animate
never overwrite without --overwrite, bad sizes are refused before anything is
allocated or computed, one line and exit 2 each, nothing on disk changed."""

from pathlib import Path

import numpy as np
import pytest

from granular_clock.cli import build_parser, main
from granular_clock.md.commands import config_from_args

from .test_simulate_lifecycle import SMALL, refused


@pytest.fixture(scope="module")
def snap_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("snap") / "run.h5"
    assert main(["simulate", *SMALL, "--duration", "6", "--snapshot-interval", "2",
                 "--out", str(path)]) == 0
    return path


@pytest.fixture
def run_copy(snap_run, tmp_path) -> Path:
    path = tmp_path / "run.h5"
    path.write_bytes(snap_run.read_bytes())
    return path


def test_export_does_not_overwrite_another_run(run_copy, tmp_path, capsys):
    other = tmp_path / "b.h5"
    other.write_bytes(run_copy.read_bytes())
    refused(tmp_path, capsys, ["export", str(run_copy), "--out", str(other)],
            "exists; replace it with --overwrite")


def test_export_default_xyz_is_not_overwritten(run_copy, tmp_path, capsys):
    assert main(["export", str(run_copy)]) == 0
    refused(tmp_path, capsys, ["export", str(run_copy)], "run.xyz' exists")
    assert main(["export", str(run_copy), "--overwrite"]) == 0


def test_animate_does_not_overwrite(run_copy, tmp_path, capsys):
    gif = tmp_path / "run.gif"
    gif.write_bytes(b"GIF89a")
    refused(tmp_path, capsys, ["animate", str(run_copy), "--quiet"], "run.gif' exists")


@pytest.mark.parametrize(("flags", "message"), [
    (["--dpi", "0"], "--dpi must be a positive number, got 0.0"),
    (["--fps", "-2"], "--fps must be a positive number"),
    (["--every", "0"], "--every must be a positive integer"),
    (["--out", "x.png"], "unknown file type '.png'"),
])
def test_animate_bad_flags(run_copy, tmp_path, capsys, flags, message):
    refused(tmp_path, capsys, ["animate", str(run_copy), "--quiet", *flags], message)


def test_a_run_with_a_file_keeps_only_a_bounded_buffer_of_samples(tmp_path, capsys,
                                                                  monkeypatch):
    """Issue 11, case 8 (``--sample-interval 1e-4`` grew memory without bound): a run
    with a file appends its samples to the file whenever SAMPLE_BUFFER_ROWS are
    waiting, so what it keeps in memory is bounded whatever the run's length.  With
    the buffer set to 500 rows, 10,001 samples take at least 20 commits, and the
    sampler never holds more than 500 rows; the file has every sample."""
    import granular_clock.md.run as run_module
    from granular_clock.io import read_run
    from granular_clock.md.operations import Sampler

    monkeypatch.setattr(run_module, "SAMPLE_BUFFER_ROWS", 500)
    most = []
    act = Sampler.act

    def watched(self, run):
        act(self, run)
        most.append(self.pending)

    monkeypatch.setattr(Sampler, "act", watched)
    out = tmp_path / "x.h5"
    status = main(["simulate", *SMALL[:-3], "--quiet", "--sample-interval", "0.01",
                   "--duration", "100", "--out", str(out)])
    assert status == 0, capsys.readouterr().err
    assert max(most) <= 500
    saved = read_run(out)
    assert saved.complete and saved.n_samples == 10_001
    assert np.allclose(saved.timeseries["t"], 0.01 * np.arange(10_001), rtol=0, atol=1e-9)
    import h5py

    from granular_clock.io.appender import read_commit

    with h5py.File(out, "r") as f:
        assert read_commit(f)["generation"] >= 20


def test_a_run_without_a_file_whose_samples_fill_the_memory_stops(monkeypatch):
    """Without a file everything stays in memory: with the machine's memory taken as
    400 kB a run keeps at most 200 samples (half of it, 1 kB each), then stops with
    a clear error instead of growing without bound."""
    import granular_clock.md.run as run_module
    from granular_clock.errors import OutputError

    monkeypatch.setattr(run_module, "physical_memory", lambda: 400_000)
    config = config_from_args(build_parser().parse_args(
        ["simulate", *SMALL[:-3], "--sample-interval", "0.01", "--duration", "100"]))
    with pytest.raises(OutputError, match="keeps 200 samples .sample_interval = 0.01"):
        run_module.simulate(config)


def test_a_model_run_too_large_is_refused(tmp_path, capsys):
    refused(tmp_path, capsys, ["model", "run", "--t-end", "1e12"],
            "makes 2e+12 samples")


def test_discs_that_cannot_be_placed_are_refused_at_once(tmp_path, capsys):
    """Issue 11, case 8: ``--n-small 15000`` spent two silent minutes of tries before
    "could not place".  15,000 small discs in the default segregated start cover 64 %
    of their half of the box, above the 54.7 % at which random sequential placement
    of equal discs jams: refused before any try (an attempted placement would
    have ended, minutes later, with the other message, "could not place")."""
    refused(tmp_path, capsys, ["simulate", "--n-small", "15000", "--duration", "10",
                               "--quiet", "--out", str(tmp_path / "x.h5")],
            "cover 64% of their region")


def test_a_placement_below_the_jamming_bound_still_runs():
    """The bound refuses only what random placement cannot reach: 60 small discs
    at 45 % coverage of their region are placed."""
    import numpy as np

    from granular_clock.md.initial import place_discs

    r = np.full(60, 0.5)
    side = float(np.sqrt(60 * np.pi * 0.25 / 0.45))
    x, y = place_discs(r, [(0.0, side, 0.0, side)] * 60, side, side, 0.0,
                       np.random.default_rng(1))
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :]) + np.eye(60) * 9
    assert d.min() >= 1.0
