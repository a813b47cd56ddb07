"""Vector figures: the model commands (and ``sweep``) write ``--format pdf`` or
``svg`` instead of PNG."""

from __future__ import annotations

import pytest

from granular_clock.cli import main

MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml"}


@pytest.mark.parametrize("fmt", ["pdf", "svg", "png"])
def test_model_stability_writes_the_asked_format(tmp_path, capsys, fmt):
    argv = ["model", "stability", "--out", str(tmp_path)]
    if fmt != "png":
        argv += ["--format", fmt]
    assert main(argv) == 0
    assert f"stability.{fmt}" in capsys.readouterr().out
    figure = tmp_path / f"stability.{fmt}"
    assert figure.read_bytes().startswith(MAGIC[fmt])
    if fmt == "svg":
        assert b"<svg" in figure.read_bytes()[:2000]
    others = {p.suffix for p in tmp_path.iterdir()} - {".json", f".{fmt}"}
    assert others == set()


def test_an_unknown_format_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["model", "stability", "--format", "gif", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "invalid choice: 'gif'" in capsys.readouterr().err
