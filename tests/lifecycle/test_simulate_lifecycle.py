"""The run lifecycle of ``granular-clock simulate``: preflight of every output,
the resume rule, precedence of flags over TOML over defaults, the lock, the
provenance history.

Every refused case checks the three promises of issue 11: exit status 2, a
one-line error naming the flag, and no file on disk changed (the folder's
listing with each file's bytes is the same before and after).
"""

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

from granular_clock.cli import build_parser, main
from granular_clock.io import read_run
from granular_clock.io.preflight import OutputLock
from granular_clock.md.commands import config_from_args

SMALL = ["--n-small", "120", "--n-big", "24", "--size-ratio", "4", "--W", "60", "--H", "50",
         "--gamma", "0.5", "--seed", "3", "--sample-interval", "2", "--quiet"]


def tree_digest(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones too) and a hash of its bytes."""
    out = {}
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            out[str(path.relative_to(folder))] = hashlib.sha1(path.read_bytes()).hexdigest()
        else:
            out[str(path.relative_to(folder))] = "<dir>"
    return out


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished run to duration 20 (about 2,500 collisions), written once."""
    folder = tmp_path_factory.mktemp("finished")
    path = folder / "run.h5"
    assert main(["simulate", *SMALL, "--duration", "20", "--out", str(path)]) == 0
    return path


@pytest.fixture
def run_file(finished, tmp_path) -> Path:
    path = tmp_path / "run.h5"
    path.write_bytes(finished.read_bytes())
    return path


def refused(tmp_path: Path, capsys, argv: list[str], message: str, cwd: Path | None = None):
    """Run ``argv`` and check exit 2, one error line holding ``message``, nothing changed."""
    before = tree_digest(tmp_path)
    old = os.getcwd()
    os.chdir(cwd or tmp_path)
    try:
        status = main(argv)
    finally:
        os.chdir(old)
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("granular-clock: error: ")
    assert message in lines[0]
    assert tree_digest(tmp_path) == before


# ----------------------------------------------------------------------- the resume rule
@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--gamma", "0.1"], "--gamma 0.1 contradicts the run file"),
        (["--alpha", "0.5"], "--alpha 0.5 contradicts"),
        (["--n-big", "5"], "--n-big 5 contradicts"),
        (["--seed", "4"], "--seed 4 contradicts"),
        (["--sample-interval", "1"], "--sample-interval 1.0 contradicts"),
    ],
)
def test_resume_refuses_a_flag_that_contradicts_the_file(run_file, tmp_path, capsys, flags,
                                                         message):
    refused(tmp_path, capsys, ["simulate", "--resume", str(run_file), "--duration", "30",
                               *flags], message)


def test_resume_accepts_a_flag_that_repeats_the_file(run_file, capsys):
    assert main(["simulate", "--resume", str(run_file), "--duration", "24", "--gamma", "0.5",
                 "--n-big", "24", "--quiet"]) == 0
    assert float(read_run(run_file).final["t"]) == 24.0


def test_resume_refuses_a_contradicting_config_file(run_file, tmp_path, capsys):
    toml = tmp_path / "other.toml"
    toml.write_text("gamma = 0.7\n")
    refused(tmp_path, capsys, ["simulate", "--resume", str(run_file), "--config", str(toml),
                               "--duration", "30"], "(gamma) 0.7 contradicts")


def test_resuming_a_finished_run_without_extending_it_is_refused(run_file, tmp_path, capsys):
    refused(tmp_path, capsys, ["simulate", "--resume", str(run_file)],
            "is finished (t = 20")
    refused(tmp_path, capsys, ["simulate", "--resume", str(run_file), "--duration", "20"],
            "is finished")
    refused(tmp_path, capsys, ["simulate", "--resume", str(run_file), "--duration", "10"],
            "already at t = 20")


def test_resume_with_collisions_alone_lifts_the_duration_limit(run_file):
    """Issue 11, case 2: a run stopped by duration, resumed with --collisions."""
    before = read_run(run_file)
    target = int(before.attrs["final_collisions"]) + 1500
    assert main(["simulate", "--resume", str(run_file), "--collisions", str(target),
                 "--quiet"]) == 0
    after = read_run(run_file)
    assert after.config.duration is None and after.config.collisions == target
    assert after.attrs["stopped_by"] == "collisions"
    assert int(after.attrs["final_collisions"]) == target
    assert float(after.final["t"]) > 20.0


def test_resume_with_out_forks_into_a_new_file_and_keeps_the_source(run_file, tmp_path):
    """Issue 11, case 1: --resume A --out B continues A's run into B, leaves A as it
    was, and B holds the uninterrupted trajectory bit for bit."""
    source_bytes = run_file.read_bytes()
    fork = tmp_path / "fork.h5"
    assert main(["simulate", "--resume", str(run_file), "--duration", "34", "--out",
                 str(fork), "--quiet"]) == 0
    assert run_file.read_bytes() == source_bytes
    whole = tmp_path / "whole.h5"
    assert main(["simulate", *SMALL, "--duration", "34", "--out", str(whole)]) == 0
    a, b = read_run(whole), read_run(fork)
    for key in ("t", "n_left", "collisions", "events"):
        np.testing.assert_array_equal(a.timeseries[key], b.timeseries[key])
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(a.final[key], b.final[key])
    assert [h["action"] for h in b.attrs["history"]] == ["start", "fork"]
    assert b.attrs["history"][1]["source"] == str(run_file)


def test_a_fork_does_not_overwrite_without_overwrite(run_file, tmp_path, capsys):
    other = tmp_path / "other.h5"
    other.write_bytes(b"precious")
    refused(tmp_path, capsys, ["simulate", "--resume", str(run_file), "--duration", "30",
                               "--out", str(other)], "exists; replace it with --overwrite")


def test_history_records_every_writer(run_file):
    assert main(["simulate", "--resume", str(run_file), "--duration", "22", "--quiet"]) == 0
    history = read_run(run_file).attrs["history"]
    assert [h["action"] for h in history] == ["start", "resume"]
    assert all(h["package_version"] for h in history)
    assert history[0]["command"].startswith("granular-clock simulate --n-small 120")
    assert history[1]["command"] == (f"granular-clock simulate --resume {run_file} "
                                     "--duration 22 --quiet")
    assert history[1]["t"] == 20.0


def test_resume_of_a_file_from_another_version_is_recorded(run_file, caplog):
    import h5py

    with h5py.File(run_file, "r+") as f:
        f.attrs["package_version"] = "0.0.1"
    assert main(["simulate", "--resume", str(run_file), "--duration", "22", "--quiet"]) == 0
    assert "written by granular_clock 0.0.1" in caplog.text
    run = read_run(run_file)
    assert run.attrs["history"][0]["package_version"] != "0.0.1"  # the start's own entry
    assert run.attrs["history"][-1]["action"] == "resume"


# ----------------------------------------------------------------------------- preflight
def test_out_in_a_plain_file_is_refused(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out",
                               str(tmp_path / "afile" / "x.h5")], "is not a folder")


def test_out_in_a_missing_folder_is_refused(tmp_path, capsys):
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out",
                               str(tmp_path / "nodir" / "x.h5")], "does not exist")


@pytest.mark.parametrize("name", ["somedir", "newdir/"])
def test_out_naming_a_folder_is_refused(tmp_path, capsys, name):
    (tmp_path / "somedir").mkdir()
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--overwrite",
                               "--out", name], "names a folder, not a file")


def test_out_in_an_unwritable_folder_is_refused(tmp_path, capsys):
    # /sys refuses new files even to root (sysfs): a stand-in for a read-only mount
    if os.access("/sys", os.W_OK) and Path("/sys/x.h5").exists():
        pytest.skip("/sys behaves unusually here")
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out", "/sys/x.h5"],
            "cannot write in the folder '/sys'")


def test_a_name_too_long_for_the_temporary_file_is_refused(tmp_path, capsys):
    """251 bytes fit the file system's 255, but not with ``.``, ``.tmp-<pid>``."""
    name = "r" * 248 + ".h5"
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out", name],
            "file name is too long")


def test_an_existing_file_is_not_overwritten_without_overwrite(run_file, tmp_path, capsys):
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out",
                               str(run_file)],
            "exists; continue it with --resume, replace it with --overwrite")


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--seed", "18446744073709551616"], "seed must be an integer in [0, 2**63 - 1"),
        (["--plot", "nodir/p.png"],
         "cannot write --plot 'nodir/p.png': the folder 'nodir' does not exist"),
        (["--plot", "p.xyz"], "--plot 'p.xyz': unknown file type '.xyz'"),
        (["--initial", "random", "--initial-state", "x.h5"],
         "--initial random contradicts --initial-state"),
        (["--log-interval", "-1"], "--log-interval must be >= 0"),
    ],
)
def test_bad_outputs_and_settings_are_refused_before_the_run(tmp_path, capsys, flags,
                                                             message):
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out", "x.h5",
                               *flags], message)


def test_an_existing_plot_is_not_overwritten(tmp_path, capsys):
    (tmp_path / "p.png").write_bytes(b"png")
    refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--out", "x.h5",
                               "--plot", "p.png"], "--plot 'p.png' exists")


# ------------------------------------------------------------------------------- locking
def test_a_second_writer_is_refused(run_file, tmp_path, capsys):
    """Issue 11, case 5: while one process holds the run file, another is refused."""
    with OutputLock(run_file):
        refused(tmp_path, capsys, ["simulate", *SMALL, "--duration", "1", "--overwrite",
                                   "--out", str(run_file)], "being written by another process")
        refused(tmp_path, capsys, ["simulate", "--resume", str(run_file), "--duration", "30"],
                "being written by another process")
    # released: the lock file is gone and the file can be written again
    assert not (tmp_path / ".run.h5.lock").exists()
    assert main(["simulate", "--resume", str(run_file), "--duration", "21", "--quiet"]) == 0


def test_a_stale_lock_file_of_a_killed_writer_is_taken_over(run_file, tmp_path):
    (tmp_path / ".run.h5.lock").write_text("999999\n")  # no flock held on it
    assert main(["simulate", "--resume", str(run_file), "--duration", "21", "--quiet"]) == 0
    assert not (tmp_path / ".run.h5.lock").exists()


# ---------------------------------------------------------------------------- precedence
def _args(*argv: str):
    return build_parser().parse_args(["simulate", *argv])


def test_collisions_alone_means_no_duration_limit(tmp_path):
    assert config_from_args(_args("--collisions", "5000")).duration is None
    toml = tmp_path / "my.toml"
    toml.write_text("gamma = 0.6\n")
    config = config_from_args(_args("--config", str(toml), "--collisions", "50000000"))
    assert config.duration is None and config.collisions == 50_000_000 and config.gamma == 0.6
    toml.write_text("collisions = 7000\n")
    assert config_from_args(_args("--config", str(toml))).duration is None
    # a duration from the file stays: both criteria, whichever comes first
    toml.write_text("duration = 300.0\n")
    config = config_from_args(_args("--config", str(toml), "--collisions", "5000"))
    assert (config.duration, config.collisions) == (300.0, 5000)
    # neither anywhere: the default duration
    assert config_from_args(_args()).duration == 20000.0


def test_flags_override_the_config_file(tmp_path):
    toml = tmp_path / "my.toml"
    toml.write_text('gamma = 0.6\nalpha = 0.9\ninitial = "random"\n')
    config = config_from_args(_args("--config", str(toml), "--gamma", "0.7"))
    assert (config.gamma, config.alpha, config.initial) == (0.7, 0.9, "random")
    assert config_from_args(_args("--config", str(toml), "--initial-state", "x.h5")).initial \
        == "file"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "is a folder, not a TOML file"),
        (b"gamma = 0.5\n\xff\xfe\n", "is not UTF-8 text"),
        (b"species = 5\n", "species must be a list of tables"),
    ],
)
def test_bad_config_files_are_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "c.toml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    refused(tmp_path, capsys, ["simulate", "--config", str(path), "--out", "x.h5"], message)


def test_the_summary_line_counts_collisions_at_the_end(tmp_path, capsys):
    out = tmp_path / "c.h5"
    assert main(["simulate", *SMALL[:-1], "--collisions", "3333", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "3,333 collisions" in printed
    run = read_run(out)
    assert run.attrs["final_collisions"] == 3333
    assert run.timeseries["collisions"][-1] < 3333  # the last sample came earlier
