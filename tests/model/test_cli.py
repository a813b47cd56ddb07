"""granular-clock model ...: JSON output and exit status 2 on bad input.

The success paths of ``model run``, ``phase-diagram`` and ``noise`` against
independent values are in test_cli_success.py.
"""

import json

import pytest
from model_reference import hopf_point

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
    """The Hopf point is checked against the independent one of model_reference.py
    (bisection on eigenvalues of a finite-difference Jacobian, exact to ~1e-9: rel
    1e-7).

    The lower transition comes from the cycle branch (method "continuation"): a
    fold of cycles.  Its location is checked against integration in
    tests/model/test_cycle_continuation.py; the window [1.60, 1.62] here only says
    the command reports that point (the pitchfork at 1.692 and the asymmetric Hopf
    point at 1.623 lie outside it).
    """
    assert main(["model", "bifurcation", "--R", "3", "--lam", "0.1", "--A-min", "1.55",
                 "--A-max", "1.95", "--n-A", "9", "--period-max", "200", "--json",
                 "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    sym = [h for h in data["hopf"] if h["branch"] == "symmetric"]
    A_h, omega_h = hopf_point(3.0)
    assert sym and sym[0]["A"] == pytest.approx(A_h, rel=1e-7)
    assert sym[0]["omega"] == pytest.approx(omega_h, rel=1e-7)
    assert 1.60 < data["lower_transition"]["A"] < 1.62
    assert data["lower_transition"]["kind"] == "fold"
    assert data["lower_transition"]["method"] == "continuation"
    assert {"symmetric", "asymmetric"} <= set(data["cycle_branches"])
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
