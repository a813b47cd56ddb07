"""The other outputs and inputs of issue 11 (cases 5 and 8): export and animate
never overwrite without --overwrite, bad sizes are refused before anything is
allocated or computed, one line and exit 2 each, nothing on disk changed."""

from pathlib import Path

import pytest

from granular_clock.cli import main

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


def test_a_run_whose_samples_fill_the_memory_stops_with_its_checkpoint(tmp_path, capsys,
                                                                       monkeypatch):
    """Issue 11, case 8 (``--sample-interval 1e-4`` grew memory without bound): with
    the machine's memory taken as 400 kB, a run keeps at most 200 samples (half
    of it, 1 kB each), then saves its checkpoint and stops with one line, exit 2.
    """
    import granular_clock.md.run as run_module
    from granular_clock.io import read_run

    monkeypatch.setattr(run_module, "physical_memory", lambda: 400_000)
    out = tmp_path / "x.h5"
    status = main(["simulate", *SMALL[:-3], "--quiet", "--sample-interval", "0.01",
                   "--duration", "100", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.strip().splitlines()) == 1
    assert "keeps 200 samples (sample_interval = 0.01, --sample-interval) in memory" in err
    saved = read_run(out)
    assert not saved.complete and saved.n_samples == 200


def test_a_model_run_too_large_is_refused(tmp_path, capsys):
    refused(tmp_path, capsys, ["model", "run", "--t-end", "1e12"],
            "makes 2e+12 samples")
