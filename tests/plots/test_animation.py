"""Animation: a valid GIF with the expected frames; the animate command."""

from __future__ import annotations

import pytest
from PIL import Image

from granular_clock.cli import main
from granular_clock.errors import UserInputError
from granular_clock.plots.animation import animate_run, frame_indices


def test_gif_has_one_frame_per_kept_snapshot(tiny_run, tmp_path):
    path = animate_run(tiny_run, tmp_path / "run.gif", fps=5, every=2)
    with Image.open(path) as image:
        assert image.format == "GIF"
        assert image.n_frames == 6  # snapshots 0, 2, ..., 10 of 11
        assert image.info["duration"] == pytest.approx(200, abs=10)  # 5 frames per second


def test_max_frames_thins_evenly():
    assert frame_indices(11, 1, max_frames=3).tolist() == [0, 5, 10]
    assert frame_indices(11, 3).tolist() == [0, 3, 6, 9]
    with pytest.raises(UserInputError, match="every"):
        frame_indices(11, 0)


def test_mp4_without_ffmpeg_is_refused(tiny_run, tmp_path, monkeypatch):
    monkeypatch.setattr("shutil.which", lambda name: None)
    with pytest.raises(UserInputError, match="ffmpeg"):
        animate_run(tiny_run, tmp_path / "run.mp4")


def test_animate_command_writes_the_gif(tiny_run_path, tmp_path, capsys):
    out = tmp_path / "anim.gif"
    status = main(["animate", str(tiny_run_path), "--out", str(out), "--fps", "4",
                   "--every", "5", "--quiet"])
    assert status == 0
    with Image.open(out) as image:
        assert image.n_frames == 3  # snapshots 0, 5, 10
    assert str(out) in capsys.readouterr().out


def test_animate_command_without_snapshots_exits_2(run_without_snapshots_path, tmp_path,
                                                   capsys):
    out = tmp_path / "anim.gif"
    status = main(["animate", str(run_without_snapshots_path), "--out", str(out)])
    assert status == 2
    err = capsys.readouterr().err
    assert "--snapshot-interval" in err and "Traceback" not in err
    assert not out.exists()
