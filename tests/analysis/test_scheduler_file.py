"""A Dask scheduler file that is not there is reported as a missing file (not as
the "missing port number" of an address)."""

import pytest

from granular_clock.analysis.sweep import _executor
from granular_clock.cli import main
from granular_clock.errors import UserInputError


@pytest.mark.parametrize("name", ["scheduler.json", "cluster/scheduler.json"])
def test_a_missing_scheduler_file_is_named_missing(tmp_path, name):
    path = tmp_path / name
    with pytest.raises(UserInputError) as info:
        _executor(str(path), None, 1)
    message = str(info.value)
    assert "scheduler file" in message and "does not exist" in message
    assert str(path) in message
    assert "missing port number" not in message


def test_the_sweep_command_says_the_scheduler_file_is_missing(tmp_path, capsys):
    path = tmp_path / "scheduler.json"
    status = main(["sweep", "--param", "gamma", "--values", "0.5", "--duration", "1",
                   "--scheduler", str(path), "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert status == 2, err
    assert len(err.splitlines()) == 1 and "does not exist" in err and "Traceback" not in err
