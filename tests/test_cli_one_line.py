"""Where the command line promises one line, it gives one line: argparse's errors,
absurd numbers, a pathological TOML file, Ctrl-C before the run loop, and a size
that is large but possibly meant (a warning line, then the run goes on)."""

import sys

import pytest

from granular_clock import cli
from granular_clock.cli import main
from granular_clock.config import read_toml
from granular_clock.errors import UserInputError
from granular_clock.md.warmup import NOTICE

TINY = ["--n-small", "30", "--n-big", "6", "--size-ratio", "3", "--W", "30", "--H", "30",
        "--quiet"]


def one_line(capsys, argv, status=2):
    assert main(argv) == status
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert "Traceback" not in captured.err
    return lines


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--gamma", "abc"],
        ["simulate", "--no-such-flag"],
        ["simulate", "--initial", "sideways"],
        ["info"],
        ["no-such-command"],
        [],
    ],
)
def test_argparse_errors_are_one_line_and_a_hint(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert 1 <= len(lines) <= 2, err
    assert lines[0].startswith("granular-clock"), err
    assert ": error: " in lines[0]
    assert "usage:" not in err
    if len(lines) == 2:
        assert "--help" in lines[1]


def test_argparse_error_names_the_sub_command(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--gamma", "abc"])
    first = capsys.readouterr().err.splitlines()[0]
    assert first.startswith("granular-clock simulate: error: argument --gamma")


def test_help_still_prints_the_usage(capsys):
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--help"])
    assert info.value.code == 0
    assert "usage:" in capsys.readouterr().out


def test_collisions_beyond_int64_is_one_line(tmp_path, capsys):
    lines = one_line(capsys, ["simulate", *TINY, "--duration", "0.01", "--collisions",
                              str(2**65), "--out", str(tmp_path / "r.h5")])
    assert len(lines) == 1
    assert lines[0].startswith("granular-clock: error: collisions")
    assert not (tmp_path / "r.h5").exists()


def test_a_toml_nested_5000_deep_is_one_line(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("gamma = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(UserInputError, match="nested"):
        read_toml(path)
    lines = one_line(capsys, ["simulate", "--config", str(path), "--out",
                              str(tmp_path / "r.h5")])
    assert len(lines) == 1 and "nested" in lines[0]
    inline = tmp_path / "deep_tables.toml"
    inline.write_text("a = " + "{b = " * 3000 + "1" + "}" * 3000 + "\n")
    with pytest.raises(UserInputError):
        read_toml(inline)


def test_ctrl_c_while_the_commands_are_loaded_is_one_line(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    lines = one_line(capsys, ["simulate"], status=130)
    assert lines == ["granular-clock: interrupted"]


def test_ctrl_c_while_the_flags_are_parsed_is_one_line(monkeypatch, capsys):
    parser = cli.build_parser()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(parser, "parse_args", interrupted)
    monkeypatch.setattr(cli, "build_parser", lambda *args, **kwargs: parser)
    lines = one_line(capsys, ["simulate"], status=130)
    assert lines == ["granular-clock: interrupted"]


def test_out_of_memory_is_one_line(monkeypatch, capsys):
    from granular_clock.md import commands

    def exhausted(args):
        raise MemoryError

    monkeypatch.setattr(commands, "config_from_args", exhausted)
    lines = one_line(capsys, ["simulate"])
    assert len(lines) == 1 and "memory" in lines[0]


def test_the_projected_size_of_a_huge_run_is_one_warning_line():
    from granular_clock.config import SimulationConfig
    from granular_clock.io.preflight import size_warning

    warning = size_warning(SimulationConfig(snapshot_interval=1e-9))
    assert warning is not None and "\n" not in warning
    assert "snapshots" in warning
    assert any(unit in warning for unit in ("GB", "TB", "PB", "EB"))
    rows = size_warning(SimulationConfig(sample_interval=1e-7, duration=1000.0))
    assert rows is not None and "samples" in rows
    assert size_warning(SimulationConfig()) is None


def test_3000_one_disc_species_are_announced_with_their_checkpoint_size():
    """Each species has its own level of cells (md/cells.py): 3000 one-disc species
    in the default box make a checkpoint of about 1.8 GB (it was written without a
    word, and took over a minute before the first sample)."""
    from granular_clock.config import SimulationConfig, Species
    from granular_clock.io.preflight import projected_size, size_warning

    config = SimulationConfig(species=tuple(Species(f"s{k}", 1, 1.0) for k in range(3000)),
                              initial="random")
    assert 1.5e9 < projected_size(config).checkpoint_bytes < 2.5e9
    warning = size_warning(config)
    assert warning is not None and "checkpoint of 1.78 GB" in warning


def test_a_run_above_the_warning_size_warns_first_and_goes_on(tmp_path, capsys, monkeypatch):
    from granular_clock.io import preflight

    monkeypatch.setattr(preflight, "WARN_BYTES", 1000)
    out = tmp_path / "r.h5"
    loud = [word for word in TINY if word != "--quiet"]
    status = main(["simulate", *loud, "--collisions", "20", "--log-interval", "0", "--out",
                   str(out)])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    # (a cold numba cache adds its one notice line before compiling: not this test's)
    lines = [line for line in captured.err.splitlines() if line != NOTICE]
    assert len(lines) == 1 and lines[0].startswith("granular-clock: warning: "), captured.err
    assert "projected" in lines[0]
    assert out.exists() and captured.out.startswith(f"wrote {out}")
    # --quiet: no warning either
    assert main(["simulate", *TINY, "--collisions", "20", "--out", str(out),
                 "--overwrite"]) == 0
    assert capsys.readouterr().err == ""


def test_a_small_run_warns_about_nothing(tmp_path, capsys):
    out = tmp_path / "r.h5"
    loud = [word for word in TINY if word != "--quiet"]
    assert main(["simulate", *loud, "--collisions", "20", "--log-interval", "0", "--out",
                 str(out)]) == 0
    assert capsys.readouterr().err in ("", NOTICE + "\n")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__]))
