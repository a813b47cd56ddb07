"""Where the model's unstable cycles end at R = 3, lam = 0.1 (issue 13, item 2;
studies/model_gluing.py draws it, docs/model.md discusses it).

Theory of a cycle passing close to a saddle with rates ``lambda_u > 0 > -lambda_s``
(leading): per passage it spends ``(1/lambda_u + 1/lambda_s) ln(1/delta) + O(1)``
(``delta`` the closest distance), so near an orbit homoclinic to the saddle the
period against ``ln(1/delta)`` is a line of slope ``k (1/lambda_u + 1/lambda_s)``
for ``k`` passages per period.  The rates come from the analytic Jacobian, the
branches from collocation: nothing is fitted to the slope.
"""

import numpy as np
import pytest

from granular_clock.model.continuation import (
    asymmetric_bifurcations,
    continue_asymmetric,
    symmetric_bifurcations,
)
from granular_clock.model.equations import SYMMETRIC_STATE, jacobian_array
from granular_clock.model.model_cycles import branch_from_hopf, closest_approach

R, LAM = 3.0, 0.1


@pytest.fixture(scope="module")
def branches():
    hopf = [p for p in symmetric_bifurcations(R, LAM, 1.0, 3.0) if p.kind == "hopf"][0]
    big = branch_from_hopf(R, LAM, hopf.A, SYMMETRIC_STATE, A_min=1.5, A_max=2.0,
                           period_max=5000.0, max_steps=600)
    asym = continue_asymmetric(R, LAM, 1.5, 1.5, 2.0)
    h = min((p for p in asymmetric_bifurcations(asym, R, LAM) if p.kind == "hopf"),
            key=lambda p: p.A)
    small = branch_from_hopf(R, LAM, h.A, h.state, A_min=1.5, A_max=2.0, n_intervals=40,
                             period_max=5000.0, max_steps=600)
    return big, small


def _near(branch, delta_max=0.06):
    delta, passages = closest_approach(branch, SYMMETRIC_STATE)
    keep = np.concatenate([[True], np.abs(np.diff(branch.T)) > 0.05])  # stalled steps
    keep &= delta < delta_max
    keep &= ~branch.stable
    return branch.p[keep], branch.T[keep], delta[keep], passages[keep]


def test_unstable_cycles_approach_homoclinic_loops_of_the_symmetric_saddle(branches):
    """Both unstable branches end with the period growing like the saddle-passage law:
    the symmetric (big) cycle past the fold passes the symmetric saddle twice per
    period (slope 2 (1/lambda_u + 1/lambda_s) = 99.3), the cycle from the asymmetric
    Hopf point (small) once (49.6).  Measured: 99.24 and 49.68 (3e-4 and 1e-3 off);
    1 % allows for the O(delta) corrections of the linear passage over delta < 0.06.
    A wrong passage count (or a slow part elsewhere on the orbit) would be off by a
    factor 2 or more."""
    big, small = branches
    A_mid = 0.5 * (big.p[-1] + small.p[-1])
    w = np.sort(np.linalg.eigvals(jacobian_array(SYMMETRIC_STATE, A_mid, R, LAM)).real)
    lu, ls = w[-1], -w[-2]
    assert lu > 0 > w[-2]  # a saddle with one unstable direction
    per = 1 / lu + 1 / ls
    for branch, k in ((big, 2), (small, 1)):
        A, T, delta, passages = _near(branch)
        assert len(T) >= 5
        assert set(passages.tolist()) == {k}
        slope = np.polyfit(np.log(1 / delta), T, 1)[0]
        assert slope == pytest.approx(k * per, rel=0.01)


def test_the_two_branches_close_in_on_one_homoclinic_parameter_from_both_sides(branches):
    """The gluing picture: the big cycle's A rises towards A*, the small cycles' A falls
    towards it, so A* lies between their last values (1.61130 and 1.61196); the
    leading-order law |A - A*| ~ delta^(1 + nu) (nu = lambda_s/lambda_u = 0.099)
    extrapolates both to the same A* within 1e-4 (measured 7.8e-5; the gap it must
    beat is the 6.6e-4 between the branches' ends)."""
    big, small = branches
    Ab, _, db, _ = _near(big)
    As, _, ds, _ = _near(small)
    assert np.all(np.diff(Ab) > 0) and np.all(np.diff(As) < 0)
    assert Ab[-1] < As[-1]
    w = np.sort(np.linalg.eigvals(jacobian_array(SYMMETRIC_STATE, 1.6116, R, LAM)).real)
    q = 1 - w[-2] / w[-1]
    stars = []
    for A, d in ((Ab, db), (As, ds)):
        X = np.column_stack([np.ones_like(d), d**q])
        stars.append(np.linalg.lstsq(X, A, rcond=None)[0][0])
    assert Ab[-1] < stars[0] < As[-1] and Ab[-1] < stars[1] < As[-1]
    assert abs(stars[0] - stars[1]) < 1e-4


def test_both_branches_end_as_homoclinic_approaches(branches):
    """Both branches stop with the signature of a homoclinic approach (period grown by
    half, monotone, largest multiplier above 1e6).  The small cycles' law
    A = A* + c exp(-T/b) is resolved over the computed cycles (b = 28 < the fitted
    span of T); the big cycle's is not (A nearly linear in T: b at the search's upper
    end, flagged resolved = False, so its A* is not reported as the end)."""
    big, small = branches
    assert big.end == small.end == "homoclinic"
    assert np.abs(big.points[-1].multipliers).max() > 1e6
    assert small.homoclinic["resolved"] and not big.homoclinic["resolved"]
    assert small.homoclinic["b"] < small.homoclinic["T_max"] / 2
