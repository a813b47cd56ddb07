"""``granular-clock model cycles`` and ``model bifurcation`` without a range (issue 13).

The symmetric state's bifurcations are checked against model_reference.py (the
model written out again, eigenvalues of a finite-difference Jacobian): every
change in the number of its unstable eigenvalues on a fine grid must be one of
the points found, and no point may be found where nothing changes.
"""

import json

import numpy as np
import pytest
from model_reference import hopf_point, pitchfork_point, symmetric_eigenvalues

from granular_clock.cli import main
from granular_clock.model.continuation import all_symmetric_bifurcations, range_containing


@pytest.mark.parametrize("R", [3.0, 4.0])
def test_every_bifurcation_of_the_symmetric_state_is_found(R):
    """Grid of 3000 log-spaced A in [0.05, 20] (spacing 0.2 %): each change of the
    number of unstable eigenvalues (independent eigenvalues) lies in a grid cell that
    holds a found point, and each found point sits in a cell with a change."""
    A = np.geomspace(0.05, 20.0, 3000)
    n_unstable = np.array([int(np.sum(symmetric_eigenvalues(a, R).real > 0)) for a in A])
    changes = np.nonzero(np.diff(n_unstable))[0]
    found = [p for p in all_symmetric_bifurcations(R, 0.1) if 0.05 < p.A < 20.0]
    cells = {int(np.searchsorted(A, p.A)) - 1 for p in found}
    assert set(changes.tolist()) == cells, (changes, [(p.kind, p.A) for p in found])
    assert len(found) >= 2  # a Hopf point and a pitchfork at both R
    lo, hi = range_containing(found)
    assert all(lo < p.A < hi for p in found)


@pytest.mark.parametrize("R", [3.0, 4.0])
def test_bifurcation_without_a_range_brackets_every_symmetric_bifurcation(R, tmp_path, capsys):
    """Issue 13, item 4: ``model bifurcation --R R --lam 0.1`` with no A range.  At R = 4
    the symmetric Hopf point lies above the old default range's 2.2; with no range
    the command finds it and the pitchfork (against the independent eigenvalue
    scans of model_reference, both exact to ~1e-9: rel 1e-7), every bifurcation
    of the JSON lies inside the rows' A range, and the range is the documented
    [0.85 A_first, 1.15 A_last] over the symmetric points."""
    A_h, omega_h = hopf_point(R)
    A_p = pitchfork_point(R)
    if R == 4.0:
        assert A_h > 2.2
    assert main(["model", "bifurcation", "--R", str(R), "--lam", "0.1", "--n-A", "3",
                 "--no-transition", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    sym = [h for h in data["hopf"] if h["branch"] == "symmetric"]
    assert sym and sym[-1]["A"] == pytest.approx(A_h, rel=1e-7)
    assert sym[-1]["omega"] == pytest.approx(omega_h, rel=1e-7)
    pitch = [p for p in data["bifurcations"]
             if p["kind"] == "pitchfork" and p["branch"] == "symmetric"]
    assert pitch and pitch[-1]["A"] == pytest.approx(A_p, rel=1e-7)
    A_rows = [row["A"] for row in data["branches"]]
    assert A_rows[0] < min(p["A"] for p in data["bifurcations"])
    assert A_rows[-1] > max(p["A"] for p in data["bifurcations"])
    first = min(p["A"] for p in data["bifurcations"] if p["branch"] == "symmetric")
    assert A_rows[0] == pytest.approx(0.85 * first, rel=1e-12)
    assert A_rows[-1] == pytest.approx(1.15 * A_h, rel=1e-7)


def test_model_cycles_from_the_hopf_point_ends_in_a_fold(tmp_path, capsys):
    """``model cycles`` from the symmetric Hopf point at R = 3: the stable cycle ends in
    a fold of cycles (one more multiplier at 1 within 1e-3, a Jordan block) and the
    branch goes on unstable; the table and figure are written."""
    assert main(["model", "cycles", "--A-min", "1.55", "--A-max", "1.95", "--period-max",
                 "200", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stable_end"]["kind"] == "fold"
    lpc = [s for s in data["branch"]["special"] if s["kind"] == "LPC"]
    assert len(lpc) == 1 and lpc[0]["p"] == data["stable_end"]["A"]
    mu = np.array([complex(*z) for z in lpc[0]["multipliers"]])
    assert np.abs(mu[:2] - 1).max() < 1e-3
    stable = np.array(data["branch"]["stable"])
    assert stable[0] and not stable[-1]
    assert (tmp_path / "cycles.csv").exists() and (tmp_path / "cycles.png").exists()


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["model", "cycles", "--A-min", "2", "--A-max", "1"], "A range"),
        (["model", "cycles", "--start", "2.1"], "no cycle at A=2.1"),
        (["model", "cycles", "--start", "1.67", "--intervals", "4"], "did not converge"),
        (["model", "cycles", "--start", "fold"], "--start must be"),
        (["model", "cycles", "--A-min", "1.9", "--A-max", "2.2"], "no Hopf point"),
    ],
)
def test_model_cycles_bad_input_exits_with_status_2_and_one_line(argv, fragment, tmp_path,
                                                                 capsys):
    """Empty range; a start where integration finds no cycle (A = 2.1, above the Hopf
    point: the symmetric state is stable); a cycle the collocation cannot converge
    on (4 intervals for a period-91 cycle); an unknown start; no Hopf point in range."""
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granular-clock: error:")
    assert fragment in err[0]


def test_symmetric_curves_and_their_bogdanov_takens_point():
    """The symmetric Hopf curve in (R, A) at lam = 0.1 against the independent Hopf
    points of model_reference (rel 1e-7), and its end: a Bogdanov-Takens point,
    where the independent Jacobian has a double zero eigenvalue (|mu| < 1e-4: the
    finite-difference Jacobian errs by ~1e-10, a double root by its square root)."""
    from granular_clock.model.two_parameter import curve_ends, symmetric_curves

    values = np.array([2.0, 2.5, 3.0, 4.0])
    curves = symmetric_curves("R", values, {"lam": 0.1})
    hopf = [c for c in curves if c.kind == "hopf-symmetric"][0]
    assert hopf.q == [2.5, 3.0, 4.0]  # no Hopf point at R = 2
    for q, A in zip(hopf.q, hopf.A, strict=True):
        assert A == pytest.approx(hopf_point(q)[0], rel=1e-7)
    ends = [e for e in curve_ends("R", values, {"lam": 0.1}, curves)
            if e["kind"] == "Bogdanov-Takens"]
    assert len(ends) == 1 and 2.0 < ends[0]["q"] < 2.5
    w = symmetric_eigenvalues(ends[0]["A"], ends[0]["q"])
    assert np.sort(np.abs(w))[1] < 1e-4


@pytest.mark.parametrize("reverse", [False, True])
def test_a_fold_curve_ending_in_a_vanishing_cycle_is_marked_at_either_end(reverse):
    """The (R, A) fold curve runs from the Bogdanov-Takens end (small R, cycle shrinking
    to amplitude ~0.008) up to R = 6: the vanishing cycle is marked whichever end of
    the curve it is at (it was only looked for at the last point)."""
    from granular_clock.model.two_parameter import Curve, crossings

    q, A = [2.145, 3.0, 6.0], [1.462, 1.611, 2.428]
    extra = [{"period": 7362.0, "amplitude_n": 0.0084}, {"period": 187.5, "amplitude_n": 0.39},
             {"period": 194.0, "amplitude_n": 0.46}]
    if reverse:
        q, A, extra = q[::-1], A[::-1], extra[::-1]
    marks = crossings([Curve("LPC", q, A, extra)])
    assert marks == [{"curves": ["LPC", "vanishing cycle"], "q": 2.145, "A": 1.462,
                      "period": 7362.0}]


def test_model_cycles_without_a_range_finds_the_hopf_point_at_R_4(tmp_path, capsys):
    """``model cycles --R 4``: the symmetric Hopf point lies above 2.2, the end of
    the fixed default range this command had; without a range it takes the range
    ``model bifurcation`` takes, [0.85 A_first, 1.15 A_last] of the symmetric
    state's bifurcations, and starts the branch at that Hopf point."""
    A_h, _ = hopf_point(4.0)
    assert A_h > 2.2
    assert main(["model", "cycles", "--R", "4", "--period-max", "40", "--intervals", "16",
                 "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    lo, hi = range_containing(all_symmetric_bifurcations(4.0, 0.1))
    assert data["A_range"] == pytest.approx([lo, hi], rel=1e-12)
    assert lo < A_h < hi
    first = data["branch"]["p"][0]
    assert first == pytest.approx(A_h, rel=1e-3)
