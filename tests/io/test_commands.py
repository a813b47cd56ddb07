"""`granular-clock info` and `granular-clock export`."""

from __future__ import annotations

import json

import pytest

from granular_clock.cli import main


def test_info_prints_a_summary(run_file, capsys):
    assert main(["info", str(run_file)]) == 0
    out = capsys.readouterr().out
    assert str(run_file) in out
    assert "complete        no" in out
    assert "samples         50 (t = 0 .. 245)" in out
    assert "simulated time  246.25" in out
    assert "gamma = 0.58" in out
    assert "[[species]]" in out


def test_info_json(run_file, run_kwargs, capsys):
    assert main(["info", str(run_file), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["complete"] is False
    assert summary["n_samples"] == 50
    assert summary["t_last"] == 245.0
    assert summary["final_time"] == 246.25
    assert summary["collisions"] == int(run_kwargs["timeseries"]["collisions"][-1])
    assert summary["n_snapshots"] == 4
    assert summary["has_checkpoint"] is True
    assert summary["config"] == run_kwargs["config"].to_dict()


def test_export_xyz_default_output(run_file, capsys):
    assert main(["export", str(run_file), "--format", "xyz", "--every", "2"]) == 0
    out = run_file.with_suffix(".xyz")
    assert out.exists()
    assert "wrote 2 frame(s)" in capsys.readouterr().out
    assert out.read_text().count("Properties=") == 2


def test_export_to_a_chosen_file(run_file, tmp_path):
    out = tmp_path / "movie.xyz"
    assert main(["export", str(run_file), "--out", str(out)]) == 0
    assert out.read_text().count("Properties=") == 4


def _one_line_error(capsys, fragment):
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("granular-clock: error: ")
    assert fragment in err
    assert "Traceback" not in err


@pytest.mark.parametrize("command", ["info", "export"])
def test_bad_files_give_exit_status_2_and_one_line(tmp_path, capsys, command):
    missing = tmp_path / "missing.h5"
    assert main([command, str(missing)]) == 2
    _one_line_error(capsys, "does not exist")

    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    assert main([command, str(junk)]) == 2
    _one_line_error(capsys, "not a readable HDF5 file")


def test_truncated_file_gives_exit_status_2(run_file, capsys):
    data = run_file.read_bytes()
    run_file.write_bytes(data[: len(data) // 2])
    assert main(["info", str(run_file)]) == 2
    _one_line_error(capsys, str(run_file))


def test_export_refuses_bad_every_and_unwritable_output(run_file, tmp_path, capsys):
    assert main(["export", str(run_file), "--every", "0"]) == 2
    _one_line_error(capsys, "--every must be a positive integer, got 0")
    assert main(["export", str(run_file), "--out", str(tmp_path / "no" / "such" / "x.xyz")]) == 2
    _one_line_error(capsys, "cannot write")
    assert main(["export", str(run_file), "--out", str(run_file)]) == 2
    _one_line_error(capsys, "would overwrite the run file")
