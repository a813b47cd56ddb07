"""read_run refuses bad files with one FileFormatError naming the path."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from granular_clock.errors import FileFormatError
from granular_clock.io import open_timeseries, read_run


def _refused(path, fragment, **kwargs):
    with pytest.raises(FileFormatError) as info:
        read_run(path, **kwargs)
    message = str(info.value)
    assert str(path) in message
    assert fragment in message
    assert "\n" not in message
    return message


def test_missing_file(tmp_path):
    _refused(tmp_path / "nope.h5", "does not exist")


def test_directory(tmp_path):
    _refused(tmp_path, "is a directory")


def test_text_file(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_text("gamma = 0.58\n")
    _refused(path, "not a readable HDF5 file")


def test_empty_file(tmp_path):
    path = tmp_path / "empty.h5"
    path.write_bytes(b"")
    _refused(path, "not a readable HDF5 file")


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.999])
def test_truncated_file(run_file, keep):
    data = run_file.read_bytes()
    run_file.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(FileFormatError) as info:
        read_run(run_file, load_checkpoint=True)
    assert str(run_file) in str(info.value)


def test_overwritten_bytes_never_give_a_raw_h5py_error(run_file):
    # Garbage in the middle: HDF5 has no checksums on raw data, so the read may
    # succeed with wrong numbers, but it must never escape as another exception.
    data = bytearray(run_file.read_bytes())
    rng = np.random.default_rng(3)
    for start in rng.integers(0, len(data) - 4096, 8):
        damaged = bytearray(data)
        damaged[start : start + 4096] = rng.integers(0, 256, 4096, dtype=np.uint8).tobytes()
        run_file.write_bytes(bytes(damaged))
        try:
            read_run(run_file, load_checkpoint=True)
        except FileFormatError as exc:
            assert str(run_file) in str(exc)


def test_hdf5_file_that_is_not_a_run_file(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f["x"] = np.arange(3)
    _refused(path, "not a granular_clock run file (no 'format' attribute")


def test_hdf5_file_of_another_format(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "someone.else"
    _refused(path, "format 'someone.else'")


def test_newer_format_version(run_file):
    from granular_clock.io import FORMAT_VERSION

    with h5py.File(run_file, "r+") as f:
        f.attrs["format_version"] = FORMAT_VERSION + 1
    _refused(run_file, f"format_version {FORMAT_VERSION + 1}, newer than")
    with pytest.raises(FileFormatError, match="newer than"):
        open_timeseries(run_file)


def test_checkpoint_asked_for_but_absent(tmp_path, small_config, make_run_data):
    from granular_clock.io import write_run

    kwargs = make_run_data(small_config)
    del kwargs["checkpoint"], kwargs["checkpoint_meta"]
    path = tmp_path / "run.h5"
    write_run(path, **kwargs)
    assert read_run(path).checkpoint is None
    _refused(path, "has no checkpoint", load_checkpoint=True)


def test_missing_group(run_file):
    with h5py.File(run_file, "r+") as f:
        del f["final"]
    _refused(run_file, "has no 'final' group")


def test_bad_config_attribute(run_file):
    from granular_clock.io.runfile import seal_static

    with h5py.File(run_file, "r+") as f:
        f.attrs["config"] = '{"gamma": 0.5, "colour": "red"}'
    # changed after the checksum was made: damaged (tests/io/test_integrity.py)
    _refused(run_file, "do not match their checksum")
    with h5py.File(run_file, "r+") as f:  # as its writer had written it
        f.attrs["static_crc"] = seal_static(f)
    _refused(run_file, "bad 'config' attribute")


def test_open_timeseries_refuses_a_missing_file(tmp_path):
    with pytest.raises(FileFormatError, match="does not exist"):
        open_timeseries(tmp_path / "nope.h5")
