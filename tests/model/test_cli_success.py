"""``granular-clock model run | phase-diagram | noise``: exit status 0, and outputs that
agree with values computed here independently of the package.

The independent reference is the model of docs/model.md written out again below
(``model_reference.field``), its symmetric state's Jacobian by central
differences and its eigenvalues by numpy, the Hopf point by bisection on the real
part of the complex pair (tests/model/model_reference.py), and trajectories by
scipy's DOP853.  None of it calls granular_clock.
"""

import json

import numpy as np
import pytest
from model_reference import (
    SYM,
    field,
    hopf_point,
    oscillatory_growth,
    pitchfork_point,
    real_growth,
    symmetric_eigenvalues,
)
from scipy.integrate import solve_ivp

from granular_clock.cli import main


@pytest.fixture(scope="module")
def hopf_R3():
    return hopf_point(3.0)


def test_independent_hopf_point_is_a_genuine_crossing(hopf_R3):
    # the reference itself: stable just above A_H, oscillatory instability just below
    A_h, omega = hopf_R3
    assert oscillatory_growth(A_h + 0.01, 3.0) < 0 < oscillatory_growth(A_h - 0.01, 3.0)
    assert real_growth(A_h, 3.0) < -0.01 and omega > 0.05


def test_model_run_trajectory_matches_an_independent_integration(tmp_path, capsys):
    """``model run`` at the paper's A = 1.67 (periodic): run.npz against DOP853 on
    ``field`` over the first 400 time units (four periods, the whole approach to the
    cycle), and the JSON attractor against the period and amplitude read off the
    trajectory of run.npz.

    Tolerances: both integrations are accurate to ~1e-8 (rtol 1e-9 / 1e-11), so
    1e-6 on the states; the period from linear interpolation of n = 1/2 crossings
    sampled every 0.5 errs by less than 1e-3 of T ~ 91, the half peak-to-peak by
    (omega dt)^2 / 8 ~ 1e-4 relative.
    """
    out = tmp_path / "run"
    assert main(["model", "run", "--A", "1.67", "--t-end", "1000", "--dt-sample", "0.5",
                 "--json", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    data = np.load(out / "run.npz")
    t, y = data["t"], data["y"]
    assert t[0] == 0.0 and t[-1] == 1000.0 and y.shape == (2001, 4)
    np.testing.assert_array_equal(summary["final_state"], y[-1])
    early = t <= 400.0
    ref = solve_ivp(lambda _, s: field(s, 1.67, 3.0), (0.0, 400.0), [1.0, 0.0, 0.0, 0.0],
                    method="DOP853", t_eval=t[early], rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(y[early], ref.y.T, atol=1e-6)
    # the attractor the command reports is the one in the trajectory
    n = y[:, 0]
    up = np.flatnonzero((n[:-1] < 0.5) & (n[1:] >= 0.5))
    crossings = t[up] + (0.5 - n[up]) / (n[up + 1] - n[up]) * (t[up + 1] - t[up])
    period = crossings[-1] - crossings[-2]
    last = t >= t[-1] - period
    attractor = summary["attractor"]
    assert attractor["periodic"] is True
    assert attractor["period"] == pytest.approx(period, rel=1e-3)
    assert attractor["amplitude_n"] == pytest.approx(np.ptp(n[last]) / 2, rel=1e-3)
    assert (out / "run.png").exists() and (out / "run.json").exists()


def test_model_run_above_the_hopf_point_settles_on_the_symmetric_state(tmp_path, capsys,
                                                                        hopf_R3):
    """At A = A_H + 0.2 every eigenvalue of the symmetric state has Re < -0.05
    (checked here): after 1000 time units the distance from it is below
    exp(-50) of the start, so 1e-6 is round-off margin, not physics."""
    A = hopf_R3[0] + 0.2
    assert symmetric_eigenvalues(A, 3.0).real.max() < -0.05
    assert main(["model", "run", "--A", f"{A:.6f}", "--json", "--out", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(summary["final_state"], SYM, atol=1e-6)
    assert summary["attractor"]["periodic"] is False


def test_model_phase_diagram_matches_eigenvalues_and_hopf_line(tmp_path, capsys):
    """``model phase-diagram`` on a 17 x 3 grid (R = 2.5, 3, 3.5; A = 1.5..2.3).

    - ``hopf_A`` of each R equals the independent Hopf point (the package uses the
      Routh-Hurwitz condition c1 c2 = c3, here bisection on eigenvalues: both exact
      to ~1e-9, so rel 1e-7);
    - where the symmetric state is stable with margin (every Re < -0.01) the regime
      is homogeneous;
    - between the pitchfork A_P and the Hopf point A_H (independent, both) the
      symmetric state is unstable and is the only fixed point (the asymmetric pair
      is born at A_P towards lower A): with a bounded flow the command must find
      the oscillation, periodic.  Points within 0.02 of A_P or A_H are skipped:
      there the growth rate (< 0.007) leaves the 3000-unit integration too short.
    """
    R_values = [2.5, 3.0, 3.5]
    assert main(["model", "phase-diagram", "--R-min", "2.5", "--R-max", "3.5", "--n-R", "3",
                 "--A-min", "1.5", "--A-max", "2.3", "--n-A", "17", "--full", "--json",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(summary["R"], R_values)
    hopf = {R: hopf_point(R)[0] for R in R_values}
    pitchfork = {R: pitchfork_point(R) for R in R_values}
    for R, got in zip(R_values, summary["hopf_A"], strict=True):
        assert got == pytest.approx(hopf[R], rel=1e-7)
    names = {code: name for name, code in summary["regime_codes"].items()}
    regime = np.asarray(summary["regime"])
    assert regime.shape == (17, 3)
    checked = {"homogeneous": 0, "periodic": 0}
    for i, A in enumerate(summary["A"]):
        for j, R in enumerate(R_values):
            if symmetric_eigenvalues(A, R).real.max() < -0.01:
                expected = "homogeneous"
            elif pitchfork[R] + 0.02 < A < hopf[R] - 0.02:
                expected = "periodic"
            else:
                continue
            assert names[int(regime[i, j])] == expected, (A, R)
            checked[expected] += 1
    assert checked["homogeneous"] >= 10 and checked["periodic"] >= 8, checked
    assert (tmp_path / "phase_diagram.png").exists()


def test_model_noise_spectrum_peaks_at_the_hopf_frequency(tmp_path, capsys, hopf_R3):
    """``model noise`` just below the Hopf point (A = A_H - 0.004, small cycle, weak
    noise D = 1e-7): the spectral peak of n is the independent Hopf frequency.

    Tolerance: the cycle's frequency differs from omega_H by O(A_H - A), under 1 %
    at 0.004 (tests/model/test_bifurcations.py); the record (20000 - 10 %) has bins
    of 2 pi / 18000 = 3.5e-4 = 0.34 % of omega_H; 2 % in all.
    """
    A_h, omega_h = hopf_R3
    A = A_h - 0.004
    assert main(["model", "noise", "--A", f"{A:.8f}", "--D", "1e-7", "--realisations", "2",
                 "--t-end", "20000", "--t-switch", "500", "--json",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["peak_omega"] == pytest.approx(omega_h, rel=0.02)
    data = np.load(tmp_path / "noise.npz")
    assert data["omega"][np.argmax(data["power"])] == pytest.approx(summary["peak_omega"])
    assert (tmp_path / "noise.png").exists()
