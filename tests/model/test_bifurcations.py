"""Hopf point, the cycle born there, and regimes from integration against eigenvalues."""

import numpy as np
import pytest

from granular_clock.model import (
    ModelParams,
    find_fixed_points,
    measure_cycle,
    symmetric_bifurcations,
)
from granular_clock.model.bifurcation import fit_period_law
from granular_clock.model.equations import SYMMETRIC_STATE
from granular_clock.model.phase_diagram import REGIME_CODES, phase_diagram

R, LAM = 3.0, 0.1


@pytest.fixture(scope="module")
def hopf():
    points = [p for p in symmetric_bifurcations(R, LAM, 1.0, 3.0) if p.kind == "hopf"]
    assert len(points) == 1
    return points[0]


def test_hopf_point_has_purely_imaginary_pair(hopf):
    w = hopf.eigenvalues
    pair = w[np.argsort(np.abs(w.real))[:2]]
    # brentq to 1e-14 in A, slope d(Re)/dA ~ 0.35: Re must vanish to ~1e-12.
    assert np.abs(pair.real).max() < 1e-10
    assert np.abs(pair.imag) == pytest.approx([hopf.omega, hopf.omega], rel=1e-8)
    others = np.delete(w, np.argsort(np.abs(w.real))[:2])
    assert np.all(others.real < -0.05)  # a genuine Hopf: the rest stays stable


def test_cycle_amplitude_grows_like_square_root_and_period_tends_to_hopf_value(hopf):
    deltas = np.array([0.004, 0.016])
    amps, periods = [], []
    for d in deltas:
        start = SYMMETRIC_STATE + np.array([0.02, -0.01, 0.0, 0.0])
        c = measure_cycle(ModelParams(hopf.A - d, R, LAM), y0=start, t_transient=6000.0)
        assert c.periodic
        amps.append(c.amplitude_n)
        periods.append(c.period)
    # Supercritical Hopf: amplitude ~ sqrt(delta), so quadrupling delta doubles it.
    # The O(delta) correction to the ratio is ~ 3 delta / (A_H - A_pitchfork) ~ 25 %
    # at most here; measured ratio is well within [1.7, 2.3].
    assert amps[1] / amps[0] == pytest.approx(2.0, rel=0.15)
    # The period differs from 2 pi / omega by O(delta): < 1 % at delta = 0.004.
    assert periods[0] == pytest.approx(2 * np.pi / hopf.omega, rel=0.01)
    assert abs(periods[0] - 2 * np.pi / hopf.omega) < abs(periods[1] - 2 * np.pi / hopf.omega)


def predicted_regime(A: float, R_value: float) -> str:
    fps = find_fixed_points(ModelParams(A, R_value, LAM))
    if fps[0].stable:
        return "homogeneous"
    if any(f.stable for f in fps[1:]):
        return "asymmetric"
    return "periodic"  # no stable fixed point in a bounded flow


def test_regimes_from_integration_agree_with_eigenvalues_away_from_transitions():
    diagram = phase_diagram(lam=LAM, R_range=(2.0, 4.0), A_range=(1.2, 2.6), n_R=5, n_A=8)
    names = {v: k for k, v in REGIME_CODES.items()}
    checked = 0
    for i, A in enumerate(diagram.A):
        for j, r in enumerate(diagram.R):
            fps = find_fixed_points(ModelParams(A, r, LAM))
            margin = min(abs(f.eigenvalues.real).min() for f in fps)
            if margin < 0.01:  # near a local bifurcation the transient is too slow
                continue
            expected = predicted_regime(A, r)
            got = names[int(diagram.regime[i, j])]
            if expected == "asymmetric" and got == "periodic":
                continue  # bistable band above the lower transition: start decides
            assert got == expected, (A, r)
            checked += 1
    assert checked >= 25


def test_period_law_fit_recognises_log_and_inverse_sqrt_divergence():
    delta = np.logspace(-6, -2, 9)
    assert fit_period_law(delta, 10 + 4 * np.log(1 / delta)).kind == "homoclinic"
    assert fit_period_law(delta, 10 + 0.5 * delta**-0.5).kind == "SNIC"
    assert fit_period_law(delta, 190 - 300 * delta**0.5).kind == "fold"
