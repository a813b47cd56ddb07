"""Parameter sweeps: local processes, a real Dask cluster on localhost, resume, errors, CLI.

The system is tiny (60 small + 12 big discs in a 40 x 40 box, 40 time units per
run), so every run takes well under a second of simulation.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import granular_clock.analysis.sweep as sweep_module
from granular_clock.analysis.sweep import (
    MANIFEST,
    SweepResult,
    point_filename,
    run_sweep,
    sweepable_parameters,
)
from granular_clock.cli import main
from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError
from granular_clock.io import read_root_attrs
from granular_clock.md.run import simulate

VALUES = [0.4, 0.6]
BIN = Path(sys.executable).parent

#: Columns that depend on the wall clock or on how the point was obtained.
NOT_PHYSICS = ("wall_seconds", "status")


def tiny_base() -> SimulationConfig:
    # exactly what the CLI flags --n-small 60 --n-big 12 --size-ratio 4 --W 40 --H 40
    # --duration 40 --sample-interval 0.5 build
    return SimulationConfig(
        species=(Species("small", 60, 1.0), Species("big", 12, 4.0)),
        W=40.0, H=40.0, duration=40.0, sample_interval=0.5,
    )


def physics(result: SweepResult):
    # missing values as None whatever the column's dtype: a column holds NaN or
    # None for a missing amplitude depending on whether other rows have numbers
    table = result.table.drop(columns=list(NOT_PHYSICS))
    return table.astype(object).where(table.notna(), None)


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> SweepResult:
    out = tmp_path_factory.mktemp("local")
    return run_sweep(tiny_base(), "gamma", VALUES, out_dir=out, max_workers=2, progress=False)


def test_local_sweep_table_files_and_manifest(local: SweepResult):
    table = local.table
    assert list(table["gamma"]) == VALUES
    assert list(table["seed"]) == [0, 1]  # base.seed + index
    assert list(table["status"]) == ["run", "run"]
    for column in ("regime", "asymmetry_small", "asymmetry_big", "oscillation_small",
                   "oscillation_big", "period", "phase_lag_big", "temperature_ratio_big",
                   "collisions", "wall_seconds", "file"):
        assert column in table
    for value, seed, name in zip(VALUES, [0, 1], table["file"], strict=True):
        assert name == point_filename("gamma", value, seed) == f"gamma={value}_seed{seed}.h5"
        assert read_root_attrs(local.out_dir / name)["complete"]
    assert (table["collisions"] > 0).all()
    assert ((table["asymmetry_small"] >= 0) & (table["asymmetry_small"] <= 0.5)).all()
    manifest = json.loads((local.out_dir / MANIFEST).read_text())
    assert manifest["parameter"] == "gamma"
    assert manifest["values"] == VALUES and manifest["seeds"] == [0, 1]
    assert SimulationConfig.from_dict(manifest["base"]) == tiny_base()
    assert manifest["rows"] == local.rows
    loaded = SweepResult.load(local.out_dir)
    assert loaded.rows == local.rows and loaded.base == tiny_base()
    # the same seeds give the same numbers as a run outside the sweep
    direct = simulate(tiny_base().replace(gamma=0.6, seed=1), handle_signals=False)
    assert int(direct.timeseries["collisions"][-1]) == table["collisions"][1]


def test_outputs_csv_json_plot(local: SweepResult, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    local.to_csv(tmp_path / "s.csv")
    back = pd.read_csv(tmp_path / "s.csv")
    assert list(back["gamma"]) == VALUES
    data = json.loads(local.to_json())
    assert data["rows"] == local.rows
    ax = local.plot()
    assert ax.get_xlabel() and len(ax.lines) >= 4
    matplotlib.pyplot.close(ax.figure)


def _wait_for(path: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists() or not path.read_text().strip():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{path} not written within {timeout} s")
        time.sleep(0.2)


@pytest.fixture
def dask_cluster(tmp_path):
    """A real scheduler and one worker, as separate processes on 127.0.0.1."""
    scheduler_file = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")  # noqa: SIM115 - closed in finally
    processes: list[subprocess.Popen] = []
    try:
        processes.append(subprocess.Popen(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--scheduler-file", str(scheduler_file), "--no-dashboard"],
            stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path,
        ))
        _wait_for(scheduler_file, 60)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        processes.append(subprocess.Popen(
            [str(BIN / "dask"), "worker", address, "--nworkers", "1", "--nthreads", "1",
             "--no-dashboard", "--no-nanny", "--host", "127.0.0.1",
             "--local-directory", str(tmp_path / "dask-worker")],
            stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path,
        ))
        from distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in reversed(processes):
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        log.close()


def test_dask_cluster_gives_the_local_numbers(local: SweepResult, dask_cluster, tmp_path):
    result = run_sweep(tiny_base(), "gamma", VALUES, out_dir=tmp_path / "dask",
                       scheduler=dask_cluster, progress=False)
    assert list(result.table["status"]) == ["run", "run"]
    # same seeds => identical numbers (bit for bit: exact comparison)
    assert physics(result).equals(physics(local))
    for name in result.table["file"]:
        assert read_root_attrs(tmp_path / "dask" / name)["complete"]


def test_replicas_on_dask_equal_local_replicas_and_are_not_run_again(dask_cluster, tmp_path):
    """Issue 17: sweeps with replicas (a value repeated with consecutive seeds) give
    the same numbers on a real Dask scheduler and worker as on local processes, and
    a second call reads the finished replicas instead of running them again."""
    values = [0.5, 0.5, 0.5]
    base = tiny_base().replace(duration=20.0)
    here = run_sweep(base, "gamma", values, out_dir=tmp_path / "local", max_workers=2,
                     progress=False)
    there = run_sweep(base, "gamma", values, out_dir=tmp_path / "dask",
                      scheduler=dask_cluster, progress=False)
    assert list(there.table["seed"]) == [0, 1, 2]
    assert physics(there).equals(physics(here))
    assert [s["replicas"] for s in there.summary] == [3]
    again = run_sweep(base, "gamma", values, out_dir=tmp_path / "dask",
                      scheduler=dask_cluster, progress=False)
    assert list(again.table["status"]) == ["read", "read", "read"]
    assert physics(again).equals(physics(here))


def test_unreachable_scheduler_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "CONNECT_TIMEOUT", 2.0)
    with pytest.raises(UserInputError, match="cannot connect"):
        run_sweep(tiny_base(), "gamma", VALUES, out_dir=tmp_path / "x",
                  scheduler="tcp://127.0.0.1:1", progress=False)


class _Stop(Exception):
    pass


def test_resume_skips_finished_and_resumes_checkpoints(local: SweepResult, tmp_path):
    out = tmp_path / "resume"
    out.mkdir()
    values = [0.4, 0.6, 0.5]  # seeds 0, 1, 2: the first two are the local sweep's points
    names = [point_filename("gamma", v, s) for v, s in zip(values, [0, 1, 2], strict=True)]
    # point 0 finished before the interruption
    shutil.copy2(local.out_dir / names[0], out / names[0])
    # point 1 interrupted: a checkpoint only (complete = False)
    calls = []

    def stop_after_some(t: float, collisions: int) -> None:
        calls.append(t)
        if len(calls) == 30:
            raise _Stop

    config1 = tiny_base().replace(gamma=0.6, seed=1, checkpoint_interval=1e-9)
    with pytest.raises(_Stop):
        simulate(config1, out=out / names[1], progress=stop_after_some, handle_signals=False)
    assert not read_root_attrs(out / names[1])["complete"]
    mtime0 = os.stat(out / names[0]).st_mtime_ns

    result = run_sweep(tiny_base(), "gamma", values, out_dir=out, max_workers=2,
                       progress=False)
    assert list(result.table["status"]) == ["read", "resumed", "run"]
    assert os.stat(out / names[0]).st_mtime_ns == mtime0  # not re-run, not rewritten
    assert result.table["wall_seconds"].isna()[0]
    # reading back and resuming give the uninterrupted sweep's numbers exactly
    assert physics(result).iloc[:2].equals(physics(local))
    assert all(read_root_attrs(out / n)["complete"] for n in names)

    mtimes = [os.stat(out / n).st_mtime_ns for n in names]
    again = run_sweep(tiny_base(), "gamma", values, out_dir=out, max_workers=1,
                      progress=False)
    assert list(again.table["status"]) == ["read"] * 3
    assert [os.stat(out / n).st_mtime_ns for n in names] == mtimes
    assert physics(again).equals(physics(result))


def test_manifest_mismatch_refused(local: SweepResult):
    before = (local.out_dir / MANIFEST).read_text()
    with pytest.raises(UserInputError, match="different sweep.*values"):
        run_sweep(tiny_base(), "gamma", [0.4, 0.7], out_dir=local.out_dir, progress=False)
    with pytest.raises(UserInputError, match="different sweep.*duration"):
        run_sweep(tiny_base().replace(duration=50.0), "gamma", VALUES,
                  out_dir=local.out_dir, progress=False)
    with pytest.raises(UserInputError, match="different sweep.*seeds"):
        run_sweep(tiny_base(), "gamma", VALUES, seeds=[5, 6], out_dir=local.out_dir,
                  progress=False)
    assert (local.out_dir / MANIFEST).read_text() == before


def test_bad_parameters_refused(tmp_path):
    with pytest.raises(UserInputError, match="cannot sweep 'gama'.*gamma.*alpha"):
        run_sweep(tiny_base(), "gama", [0.5], out_dir=tmp_path)
    with pytest.raises(UserInputError, match="cannot sweep 'species'"):
        run_sweep(tiny_base(), "species", [0.5], out_dir=tmp_path)
    with pytest.raises(UserInputError, match="alpha must be in"):
        run_sweep(tiny_base(), "alpha", [0.9, 1.5], out_dir=tmp_path)
    with pytest.raises(UserInputError, match="one seed per value"):
        run_sweep(tiny_base(), "gamma", [0.4, 0.5], seeds=[1], out_dir=tmp_path)
    with pytest.raises(UserInputError, match="distinct"):
        run_sweep(tiny_base(), "gamma", [0.4, 0.4], seeds=[1, 1], out_dir=tmp_path)
    assert "gamma" in sweepable_parameters() and "seed" not in sweepable_parameters()
    assert not list(tmp_path.iterdir())  # nothing written for bad input


CLI_TINY = ["--n-small", "60", "--n-big", "12", "--size-ratio", "4", "--W", "40",
            "--H", "40", "--duration", "40", "--sample-interval", "0.5"]


def test_cli_reads_back_a_finished_sweep(local: SweepResult, tmp_path, capsys):
    out = tmp_path / "cli"
    shutil.copytree(local.out_dir, out)
    status = main(["sweep", "--param", "gamma", "--values", "0.4,0.6", "--out", str(out),
                   *CLI_TINY, "--workers", "1", "--json", "--quiet"])
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["status"] for r in data["rows"]] == ["read", "read"]
    assert [r["collisions"] for r in data["rows"]] == list(local.table["collisions"])
    for name in ("sweep.csv", "sweep.json", "bifurcation.png"):
        assert (out / name).stat().st_size > 0
    status = main(["sweep", "--range", "0.4", "0.6", "2", "--out", str(out), *CLI_TINY,
                   "--workers", "1", "--format", "pdf"])
    assert status == 0
    text = capsys.readouterr().out
    assert "asymmetry_small" in text and "read" in text
    assert str(out / "bifurcation.pdf") in text  # --format pdf: a vector figure
    assert (out / "bifurcation.pdf").read_bytes().startswith(b"%PDF")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--param", "bogus", "--values", "1"], "bogus"),
        (["--values", "0.4,abc"], "not a number"),
        (["--range", "0.4", "0.6", "0"], "positive integer"),
        (["--values", "0.4", "--workers", "0"], "--workers"),
        (["--values", "0.4,-1"], "gamma must be a positive number"),
    ],
)
def test_cli_bad_input_exit_2(argv, message, tmp_path, capsys):
    status = main(["sweep", *argv, "--out", str(tmp_path / "o"), *CLI_TINY])
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_cli_exit_2_in_a_subprocess(local: SweepResult, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "granular_clock.cli", "sweep", "--values", "0.4,0.7",
         "--out", str(local.out_dir), *CLI_TINY],
        capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "different sweep" in proc.stderr
    assert np.isfinite(local.table["collisions"]).all()


def test_eggers_pitchfork_fixed_points():
    from granular_clock.model.eggers import eggers_rhs
    from granular_clock.plots.sweep import EGGERS_A_CRITICAL, eggers_branches

    A = np.array([0.2, 0.3, 0.45, 0.49, 0.51, 0.7])
    branches = eggers_branches(A)
    asym = branches["asymmetry"]
    assert EGGERS_A_CRITICAL == 0.5
    assert (asym[A < 0.5] > 0).all() and (asym[A > 0.5] == 0).all()
    assert np.all(np.diff(asym[A < 0.5]) < 0)  # the branch closes as A rises to A_c
    for a, value in zip(A[A < 0.5], asym[A < 0.5], strict=True):
        assert abs(eggers_rhs(0.5 + value, a)) < 1e-10
        assert abs(eggers_rhs(0.5 - value, a)) < 1e-10  # the mirror state
        # stable: the slope of the right-hand side is negative there
        assert eggers_rhs(0.5 + value + 1e-6, a) < 0 < eggers_rhs(0.5 + value - 1e-6, a)
    # supercritical: a^2 ~ (A_c - A) close to A_c
    near = eggers_branches([0.499, 0.496])["asymmetry"]
    assert near[1] ** 2 / near[0] ** 2 == pytest.approx(4.0, rel=0.05)


def test_one_component_helpers(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from granular_clock.analysis.sweep import one_component_config, one_component_sweep
    from granular_clock.plots.sweep import critical_value, plot_one_component

    base = one_component_config()
    assert len(base.species) == 1 and base.initial == "random"
    with pytest.raises(UserInputError, match="single species"):
        one_component_sweep([0.5], out_dir=tmp_path, base=tiny_base())
    table = pd.DataFrame({
        "gamma": [0.6, 0.8, 1.0, 1.2],
        "asymmetry_disc": [0.3, 0.2, 0.04, 0.03],
        "regime": ["asymmetric", "asymmetric", "homogeneous", "homogeneous"],
    })
    axes, gamma_c = plot_one_component(table)
    assert gamma_c == pytest.approx(0.9)
    assert critical_value(table["gamma"], table["asymmetry_disc"], 0.1) == pytest.approx(0.9)
    assert np.isnan(critical_value(table["gamma"], table["asymmetry_disc"], 0.5))
    matplotlib.pyplot.close(axes[0].figure)
