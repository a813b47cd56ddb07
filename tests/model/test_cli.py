"""granular-clock model ...: JSON output and exit status 2 on bad input."""

import json

import pytest

from granular_clock.cli import main


def test_stability_json_lists_fixed_points_with_eigenvalue_pairs(tmp_path, capsys):
    assert main(["model", "stability", "--A", "1.67", "--R", "3", "--lam", "0.1", "--json",
                 "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    kinds = [f["kind"] for f in data["fixed_points"]]
    assert kinds[0] == "symmetric" and kinds.count("asymmetric") == 2
    assert all(len(z) == 2 for f in data["fixed_points"] for z in f["eigenvalues"])
    assert (tmp_path / "stability.png").exists()


def test_bifurcation_json_has_hopf_lower_transition_and_branches(tmp_path, capsys):
    assert main(["model", "bifurcation", "--R", "3", "--lam", "0.1", "--A-min", "1.55",
                 "--A-max", "1.95", "--n-A", "9", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    sym = [h for h in data["hopf"] if h["branch"] == "symmetric"]
    assert sym and 1.87 < sym[0]["A"] < 1.89 and sym[0]["omega"] > 0
    assert 1.60 < data["lower_transition"]["A"] < 1.62
    assert data["lower_transition"]["kind"] in ("homoclinic", "SNIC", "fold")
    assert {"A", "regime", "amplitude_n", "amplitude_m", "period"} <= set(data["branches"][0])
    assert (tmp_path / "bifurcation.csv").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["model", "stability", "--A", "0"],
        ["model", "stability", "--A", "1", "--lam=-0.1"],
        ["model", "stability", "--A", "1", "--R=-1"],
        ["model", "run", "--D=-1e-3"],
        ["model", "bifurcation", "--A-min", "2", "--A-max", "1"],
        ["model", "phase-diagram", "--R-min", "3", "--R-max", "3"],
    ],
)
def test_bad_parameters_exit_with_status_2_and_one_line(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granular-clock: error:")
