"""The checksum of what defines the system (``format_version`` 3): a few damaged
bytes of the stored configuration (``gamma``, the plate's amplitude), of the
species' constants or of the box's layout make every reader refuse the file
with one line (exit status 2 on the command line), instead of reporting, or
continuing, the wrong physics.  Files of earlier versions, without the
checksum, are read with a one-line warning (``tests/io/test_old_files.py``).

The damage is made to the bytes of a real run file (the configuration's JSON
text, found in the file and changed in place, as a bad disk sector would) or
through h5py (a value rewritten without its checksum).
"""

from __future__ import annotations

import json
import logging
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

from granular_clock.cli import main
from granular_clock.config import Partition, SimulationConfig, Species
from granular_clock.errors import FileFormatError
from granular_clock.io import open_timeseries, read_root_attrs, read_run, write_run
from granular_clock.md.run import simulate

CONFIG = SimulationConfig(
    species=(Species("small", 40, 1.0), Species("big", 8, 3.0, mass=2.0)),
    W=30.0, H=30.0, gamma=0.58, duration=8.0, sample_interval=0.5, snapshot_interval=2.0,
    seed=11, floor="vibrating", floor_amplitude=0.25, floor_frequency=0.5,
    partitions=(Partition(15.0, 0.0, 12.0), Partition(15.0, 16.0, 30.0)),  # a window
)
#: Damages of the stored configuration: the JSON text before and after.
DAMAGES = {
    "gamma": (b'"gamma": 0.58', b'"gamma": 0.88'),
    "plate amplitude": (b'"floor_amplitude": 0.25', b'"floor_amplitude": 0.75'),
}


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    path = tmp_path_factory.mktemp("integrity") / "run.h5"
    simulate(CONFIG, out=path, handle_signals=False)
    return path


def _damaged(good, tmp_path, damage: str):
    before, after = DAMAGES[damage]
    data = good.read_bytes()
    assert data.count(before) == 1, (damage, data.count(before))
    path = tmp_path / "damaged.h5"
    path.write_bytes(data.replace(before, after))
    return path


def _refused_line(capsys, argv, path) -> str:
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("granular-clock: error: ") and str(path) in err, err
    assert "damaged" in err and "checksum" in err, err
    return err


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_the_good_file_reads_and_the_damage_is_where_the_config_is(good, tmp_path, damage):
    run = read_run(good)
    assert run.config.gamma == 0.58 and run.config.floor_amplitude == 0.25
    path = _damaged(good, tmp_path, damage)
    with pytest.raises(FileFormatError, match="damaged") as info:
        read_run(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)
    for reader in (read_root_attrs, open_timeseries):
        with pytest.raises(FileFormatError, match="damaged"):
            reader(path)
    with pytest.raises(FileFormatError, match="damaged"):
        read_run(path, load_checkpoint=True, load_snapshots=False)


COMMANDS = {
    "info": ["info"],
    "info --json": ["info", "--json"],
    "analyze": ["analyze"],
    "export": ["export", "--out", "{tmp}/out.xyz"],
    "export gsd": ["export", "--format", "gsd", "--out", "{tmp}/out.gsd"],
    "animate": ["animate", "--out", "{tmp}/out.gif", "--quiet"],
    "fluxes": ["fluxes"],
}


@pytest.mark.parametrize("damage", list(DAMAGES))
@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_refuses_a_damaged_file_with_one_line(good, tmp_path, capsys, damage,
                                                            command):
    path = _damaged(good, tmp_path, damage)
    argv = [word.format(tmp=tmp_path) for word in COMMANDS[command]]
    _refused_line(capsys, [argv[0], str(path), *argv[1:]], path)
    assert not list(tmp_path.glob("out.*"))  # nothing written


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_resume_and_fork_refuse_a_damaged_file(good, tmp_path, capsys, damage):
    path = _damaged(good, tmp_path, damage)
    data = path.read_bytes()
    _refused_line(capsys, ["simulate", "--resume", str(path), "--duration", "12", "--quiet"],
                  path)
    assert path.read_bytes() == data  # not rewritten
    _refused_line(capsys, ["simulate", "--resume", str(path), "--duration", "12",
                           "--out", str(tmp_path / "fork.h5"), "--quiet"], path)
    assert not (tmp_path / "fork.h5").exists()


def test_view_refuses_a_damaged_file_before_it_serves(good, tmp_path):
    path = _damaged(good, tmp_path, "gamma")
    done = subprocess.run([sys.executable, "-m", "granular_clock.cli", "view", str(path),
                           "--port", "0", "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.count("\n") == 1 and "damaged" in done.stderr, done.stderr


def _rewrite(path, edit) -> None:
    with h5py.File(path, "r+") as f:
        edit(f)


EDITS = {
    "root gamma": lambda f: f.attrs.modify("gamma", 0.88),
    "species of a disc": lambda f: f["final/species"].__setitem__(0, 1),
    "mass of a disc": lambda f: f["final/mass"].__setitem__(3, 5.0),
    "diameter in the snapshots": lambda f: f["snapshots/diameter"].__setitem__(2, 9.0),
    "partition in the layout": lambda f: f.attrs.modify(
        "config", f.attrs["config"].replace('"top": 12.0', '"top": 13.0')),
    "event kinds": lambda f: f["timeseries/events"].attrs.modify(
        "kinds", json.dumps(list(reversed(json.loads(f["timeseries/events"].attrs["kinds"]))))),
    "species names": lambda f: f["timeseries/species"].__setitem__(0, "big"),
    "the checksum's list": lambda f: f.attrs.modify(
        "checksum_covers", json.dumps(json.loads(f.attrs["checksum_covers"])[1:])),
}


@pytest.mark.parametrize("edit", list(EDITS))
def test_a_static_piece_rewritten_without_its_checksum_is_refused(good, tmp_path, edit):
    path = tmp_path / "edited.h5"
    shutil.copy(good, path)
    with h5py.File(path, "r") as f:
        assert f.attrs["config"].count('"top": 12.0') == 1
    _rewrite(path, EDITS[edit])
    with pytest.raises(FileFormatError, match="damaged"):
        read_run(path)


def test_a_write_run_file_is_covered_too(tmp_path, run_kwargs):
    path = tmp_path / "whole.h5"
    write_run(path, **run_kwargs)
    with h5py.File(path, "r") as f:
        assert f.attrs["format_version"] == 3 and "static_crc" in f.attrs
    read_run(path)
    _rewrite(path, lambda f: f["final/diameter"].__setitem__(0, 7.0))
    with pytest.raises(FileFormatError, match="damaged"):
        read_run(path)


KILLED = """
import os, sys
from granular_clock.config import SimulationConfig, Species
from granular_clock.md.operations import Action
from granular_clock.md.run import Run
from granular_clock.md.triggers import Periodic

config = SimulationConfig(species=(Species("small", 40, 1.0), Species("big", 8, 3.0)),
                          W=30.0, H=30.0, gamma=0.5, duration=10.0, sample_interval=1.0,
                          snapshot_interval=2.0, seed=7)
run = Run(config, out=sys.argv[1], handle_signals=False)

def die(run):
    run.checkpoint()
    os._exit(9)

run.add(Action(die, Periodic(4.0, phase=4.0)))
run.run()
"""


def test_good_files_read_without_a_warning_killed_resumed_and_forked(tmp_path, caplog):
    path = tmp_path / "killed.h5"
    done = subprocess.run([sys.executable, "-c", KILLED, str(path)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 9, done.stderr
    with caplog.at_level(logging.WARNING, logger="granular_clock"):
        assert not read_run(path).complete  # read live (SWMR)
        fork = tmp_path / "fork.h5"
        assert main(["simulate", "--resume", str(path), "--out", str(fork), "--quiet"]) == 0
        assert main(["simulate", "--resume", str(path), "--quiet"]) == 0
        for p in (path, fork):
            run = read_run(p, load_checkpoint=True)
            assert run.complete
            with h5py.File(p, "r") as f:
                assert f.attrs["format_version"] == 3
    assert not [r for r in caplog.records if "checksum" in r.getMessage()]
    np.testing.assert_array_equal(read_run(path).final["x"], read_run(fork).final["x"])


# -- a damaged file is never taken for a torn first write (review of the seams work) ------

def test_run_or_read_refuses_a_damaged_file_instead_of_running_over_it(tmp_path):
    """Sweeps and ``reproduce`` pick up their files with ``run_or_read``, which starts
    a torn first write again: a damaged file of ours must be refused, not replaced."""
    from granular_clock.errors import DamagedFileError
    from granular_clock.md.run import file_state, run_or_read

    config = CONFIG.replace(duration=2.0, snapshot_interval=None)
    path = tmp_path / "point.h5"
    run_or_read(config, path)
    _rewrite(path, lambda f: f["final/mass"].__setitem__(0, 2.0))
    inode = path.stat().st_ino
    with pytest.raises(DamagedFileError, match="damaged"):
        file_state(path, config)
    with pytest.raises(DamagedFileError, match="damaged"):
        run_or_read(config, path)
    assert path.stat().st_ino == inode
    with h5py.File(path, "r") as f:
        assert f["final/mass"][0] == 2.0  # the damaged file is still there, untouched


def test_a_lowered_format_version_does_not_turn_the_check_off(good, tmp_path, capsys):
    """gamma damaged in both its copies, and format_version set to 2 (whose files have
    no checksum and are read with a warning): the file still carries the checksum of
    version 3, so it is refused, and a fork cannot re-seal the damage."""
    path = tmp_path / "lowered.h5"
    shutil.copy(good, path)

    def edit(f):
        f.attrs.modify("config", f.attrs["config"].replace('"gamma": 0.58', '"gamma": 0.9'))
        f.attrs.modify("gamma", 0.9)
        f.attrs.modify("format_version", 2)

    _rewrite(path, edit)
    with pytest.raises(FileFormatError, match="damaged"):
        read_run(path)
    fork = tmp_path / "fork.h5"
    status = main(["simulate", "--resume", str(path), "--out", str(fork), "--duration", "9"])
    err = capsys.readouterr().err
    assert status == 2 and "damaged" in err, err
    assert not fork.exists()
