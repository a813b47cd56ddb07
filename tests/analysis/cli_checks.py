"""Checks shared by the analysis commands' tests."""

from granular_clock.cli import main


def check_plot_refusals(command, run_file, tmp_path, capsys):
    """``analyze --plot`` and ``fluxes --plot`` gave tracebacks for a missing folder or
    an unknown extension, and replaced an existing figure unasked."""
    keep = tmp_path / "keep.png"
    keep.write_bytes(b"mine")
    for plot in (tmp_path / "nowhere" / "x.png", tmp_path / "x.foo", keep):
        status = main([command, str(run_file), "--plot", str(plot)])
        err = capsys.readouterr().err
        assert status == 2, err
        assert err.count("\n") == 1 and "Traceback" not in err, err
    assert keep.read_bytes() == b"mine"
    assert main([command, str(run_file), "--plot", str(keep), "--overwrite"]) == 0
    capsys.readouterr()
    assert keep.read_bytes() != b"mine"

