"""Continuation of limit cycles by collocation: systems with known answers, then the model.

Known answers:

- the **Bautin normal form** ``dz/dt = (b1 + i) z + b2 z |z|^2 - z |z|^4`` (b2 = 1):
  cycles ``|z|^2 = rho`` with ``b1 = rho^2 - b2 rho``, period exactly ``2 pi``,
  non-trivial multiplier ``exp(2 pi * 2 rho (b2 - 2 rho))``; the two branches meet in a
  fold of cycles at ``b1 = -b2^2/4``, ``rho = b2/2``, where that multiplier is 1;
- a planar system with a **homoclinic orbit** at ``mu = 0``:
  ``x' = C y, y' = C (x - x^2 + y (mu + H))``, ``H = y^2/2 - x^2/2 + x^3/3``, ``C = 2``.
  Since ``dH/dt = C y^2 (mu + H)`` the level ``H = -mu`` is invariant: the cycles are
  the closed levels ``-1/6 < H < 0`` (born in a Hopf point at ``(1, 0)``,
  ``mu = 1/6``), their period is an elliptic integral over ``C`` (quadrature below),
  and as ``mu -> 0`` they approach the loop ``H = 0`` of the saddle ``(0, 0)``
  (eigenvalues ``+-C``), so ``T = (1/C) ln(1/mu) + const + o(1)``.
"""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from granular_clock.model.collocation import Problem, multipliers
from granular_clock.model.cycle_branch import continue_cycles, start_from_hopf
from granular_clock.model.equations import SYMMETRIC_STATE, jacobian_array, rhs_array
from granular_clock.model.model_cycles import (
    branch_from_hopf,
    branch_from_integration,
    lower_end,
    model_problem,
)

B2 = 1.0


def bautin_f(x, b1):
    X, Y = x[..., 0], x[..., 1]
    r2 = X * X + Y * Y
    g = B2 * r2 - r2 * r2
    return np.stack([(b1 + g) * X - Y, X + (b1 + g) * Y], -1)


def bautin_fx(x, b1):
    X, Y = x[..., 0], x[..., 1]
    r2 = X * X + Y * Y
    g = B2 * r2 - r2 * r2
    c = 2 * (B2 - 2 * r2)
    J = np.empty(x.shape + (2,))
    J[..., 0, 0] = b1 + g + X * c * X
    J[..., 0, 1] = -1 + X * c * Y
    J[..., 1, 0] = 1 + Y * c * X
    J[..., 1, 1] = b1 + g + Y * c * Y
    return J


def energy(X, Y):
    return Y * Y / 2 - X * X / 2 + X**3 / 3


#: time scale of the loop system: the field is multiplied by C, so the saddle's
#: eigenvalues are +-C and the law's slope b = 1/C (not 1, which is its own inverse)
C = 2.0


def loop_f(x, mu):
    X, Y = x[..., 0], x[..., 1]
    return C * np.stack([Y, X - X * X + Y * (mu + energy(X, Y))], -1)


def loop_fx(x, mu):
    X, Y = x[..., 0], x[..., 1]
    J = np.zeros(x.shape + (2,))
    J[..., 0, 1] = 1.0
    J[..., 1, 0] = 1 - 2 * X + Y * (X * X - X)
    J[..., 1, 1] = mu + energy(X, Y) + Y * Y
    return C * J


def level_period(h):
    """Period of the closed level H = h (-1/6 < h < 0) by quadrature.

    With the roots x3 < x1 < x2 of h + x^2/2 - x^3/3 and x = x1 + (x2 - x1) sin^2(phi),
    T = 4 int_0^{pi/2} dphi / sqrt(2/3 (x - x3)): a smooth integrand.
    """
    x3, x1, x2 = np.sort(np.roots([-1 / 3, 1 / 2, 0, h]).real)
    g = lambda phi: 4 / np.sqrt(2 / 3 * (x1 + (x2 - x1) * np.sin(phi) ** 2 - x3))  # noqa: E731
    return quad(g, 0, np.pi / 2, epsabs=1e-14, epsrel=1e-14)[0]


@pytest.fixture(scope="module")
def bautin():
    problem = Problem(bautin_f, bautin_fx, 2, "beta1")
    orbit, tangent = start_from_hopf(problem, np.zeros(2), 0.0, n_intervals=20)
    return problem, continue_cycles(problem, orbit, tangent, p_min=-0.5, p_max=0.3,
                                    step=0.02, max_step=0.1)


def test_bautin_fold_of_cycles_is_located_at_the_closed_form(bautin):
    """LPC at b1 = -1/4, |z| = 1/sqrt 2; the branch from the (subcritical) Hopf point is
    unstable up to the fold and stable after it.  The location is a zero of dp/ds
    to 1e-9 on a parabola in p, so p is exact to round-off: 1e-10; the amplitude
    is the collocation's (error ~h^8, far below 1e-8)."""
    problem, branch = bautin
    folds = [s for s in branch.special if s.kind == "LPC"]
    assert len(folds) == 1
    fold = folds[0].point
    assert fold.p == pytest.approx(-B2**2 / 4, abs=1e-10)
    assert fold.amplitude[0] == pytest.approx(np.sqrt(B2 / 2), rel=1e-8)
    # both multipliers (trivial and critical) at 1: a Jordan block, whose eigenvalues
    # split like sqrt(round-off) ~ 1e-7 when perturbed; 1e-5 is that margin
    np.testing.assert_allclose(fold.multipliers, [1.0, 1.0], atol=1e-5)
    i = folds[0].index
    assert not any(c.stable for c in branch.points[1:i + 1])
    assert all(c.stable for c in branch.points[i + 1:])


def test_bautin_branch_has_the_exact_period_radius_and_multipliers(bautin):
    """Along both branches: b1 = rho^2 - b2 rho at the computed radius, T = 2 pi and
    the non-trivial multiplier exp(4 pi rho (b2 - 2 rho)); collocation error at 20
    intervals of degree 4 is ~1e-10 here (1e-8 leaves a factor 100)."""
    _, branch = bautin
    assert branch.end == "range" and len(branch.points) > 10
    for c in branch.points:
        rho = c.amplitude[0] ** 2
        assert c.p == pytest.approx(rho**2 - B2 * rho, abs=1e-8)
        assert c.T == pytest.approx(2 * np.pi, rel=1e-9)
        assert abs(c.multipliers[0] - 1) < 1e-8
        assert c.multipliers[1].real == pytest.approx(np.exp(4 * np.pi * rho * (B2 - 2 * rho)),
                                                      rel=1e-6, abs=1e-12)


def test_homoclinic_approach_recovers_the_logarithmic_period_law():
    """From the Hopf point at mu = 1/6 the unstable cycles grow to the homoclinic loop at
    mu = 0.  Checks: the branch ends as a homoclinic approach; each period equals the
    exact one of the level H = -mu to 1e-6 relative where mu > 1e-6 (below that T(mu)
    is ill-conditioned: dT/dmu = -1/mu turns a round-off of 1e-15 in mu into 1e-9/mu
    in T); the fitted law T = b ln(1/(mu - mu*)) has b = 1/lambda_u = 1/C within 1 %
    (the o(1) correction of the law over the fitted range 1e-9 < mu < 1e-4 is below
    0.1 %) and mu* = 0 within 1e-7."""
    problem = Problem(loop_f, loop_fx, 2, "mu")
    orbit, tangent = start_from_hopf(problem, np.array([1.0, 0.0]), 1 / 6, n_intervals=40)
    branch = continue_cycles(problem, orbit, tangent, p_min=-0.1, p_max=0.5, step=0.02,
                             max_step=0.05, period_max=25.0 / C)
    assert branch.end == "homoclinic"
    assert np.all(np.diff(branch.T) > 0)
    checked = 0
    for c in branch.points:
        if c.p > 1e-6:
            assert c.T == pytest.approx(level_period(-c.p) / C, rel=1e-6), c.p
            checked += 1
    assert checked >= 10
    fit = branch.homoclinic
    assert fit["b"] == pytest.approx(1.0 / C, rel=0.01)
    assert abs(fit["p_star"]) < 1e-7
    assert not any(c.stable for c in branch.points)  # dH/dt = C y^2 (mu + H): repelling


# ----------------------------------------------------------------------------- the model
R, LAM = 3.0, 0.1


@pytest.fixture(scope="module")
def model_branch():
    """The model's branch from the symmetric Hopf point through the fold of cycles."""
    from granular_clock.model.continuation import symmetric_bifurcations

    hopf = [p for p in symmetric_bifurcations(R, LAM, 1.0, 3.0) if p.kind == "hopf"][0]
    return branch_from_hopf(R, LAM, hopf.A, SYMMETRIC_STATE, A_min=1.5, A_max=2.0,
                            period_max=205.0)


def _field(A):
    return lambda _t, y: rhs_array(y, A, R, LAM)


def _integrated_cycle(A, y0, t_transient, period):
    """Period (n = 1/2 upward crossings) and half peak-to-peak of n and m (extrema
    located as events of dn/dt = 0, dm/dt = 0) by DOP853 at rtol 1e-12."""
    f = _field(A)
    y = solve_ivp(f, (0, t_transient), y0, method="LSODA", rtol=1e-10, atol=1e-12).y[:, -1]

    def cross(_t, z):
        return z[0] - 0.5

    cross.direction = 1.0

    def dn(_t, z):
        return f(0, z)[0]

    def dm(_t, z):
        return f(0, z)[1]

    s = solve_ivp(f, (0, 2.2 * period), y, method="DOP853", rtol=1e-12, atol=1e-14,
                  events=(cross, dn, dm))
    tc = s.t_events[0]
    T = tc[-1] - tc[-2]
    n_ext = s.y_events[1][:, 0][-4:]
    m_ext = s.y_events[2][:, 1][-4:]
    return T, 0.5 * np.ptp(n_ext), 0.5 * np.ptp(m_ext), s.y_events[0][-1]


def test_model_branch_agrees_with_direct_integration_where_stable(model_branch):
    """At two stable cycles of the branch (A ~ 1.80 and ~ 1.66, largest non-trivial
    multipliers 0.05 and 2e-3) the integration from the Fig. 1a start, after a
    transient of 1500 (the transient decays like mu^(t/T): below 1e-16), gives the
    same period and amplitudes to 1e-6 relative (two periods by DOP853 at rtol
    1e-12 with events at the section and at the extrema; collocation error ~1e-9)."""
    stable = [c for c in model_branch.points if c.stable]
    for target in (1.80, 1.66):
        c = min(stable, key=lambda c: abs(c.p - target))
        assert abs(c.p - target) < 0.03
        T, amp_n, amp_m, _ = _integrated_cycle(c.p, [1.0, 0.0, 0.0, 0.0], 1500.0, c.T)
        assert c.T == pytest.approx(T, rel=1e-6)
        assert c.amplitude[0] == pytest.approx(amp_n, rel=1e-6)
        assert c.amplitude[1] == pytest.approx(amp_m, rel=1e-6)


def _fd_monodromy(A, x0, T, eps=1e-6):
    f = _field(A)
    M = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = eps
        ends = [solve_ivp(f, (0, T), x0 + s * e, method="DOP853", rtol=1e-12,
                          atol=1e-14).y[:, -1] for s in (1, -1)]
        M[:, j] = (ends[0] - ends[1]) / (2 * eps)
    return M


def _variational_monodromy(A, x0, T):
    def f(_t, z):
        M = z[4:].reshape(4, 4)
        return np.concatenate([rhs_array(z[:4], A, R, LAM),
                               (jacobian_array(z[:4], A, R, LAM) @ M).ravel()])

    z = solve_ivp(f, (0, T), np.concatenate([x0, np.eye(4).ravel()]), method="DOP853",
                  rtol=1e-12, atol=1e-14).y[:, -1]
    return z[4:].reshape(4, 4)


def _largest_nontrivial(w):
    w = np.delete(w, np.argmin(np.abs(w - 1.0)))
    return np.abs(w).max()


def test_model_multipliers_agree_with_finite_difference_monodromy(model_branch):
    """The largest non-trivial multiplier from the collocation's condensed monodromy
    against independent monodromy matrices:

    - a stable cycle at A ~ 1.72 against central differences (eps = 1e-6) of DOP853
      flows at rtol 1e-12: entry errors ~1e-12/eps + eps^2 ~ 1e-6 on a matrix of
      norm ~1, so 1e-4 relative on the multiplier 2e-3 (measured 2e-7);
    - the last unstable cycle past the fold (multiplier ~130) against the
      variational equations dM/dt = J M (DOP853, rtol 1e-12), 1e-5 relative
      (measured 4e-7).  Finite differences fail there: the cycle passes the saddle
      so closely that a perturbation of 1e-6 is amplified into the nonlinear range.
    """
    pts = model_branch.points
    stable = min((c for c in pts if c.stable), key=lambda c: abs(c.p - 1.72))
    assert abs(stable.p - 1.72) < 0.03
    w = np.linalg.eigvals(_fd_monodromy(stable.p, stable.orbit.X[0], stable.T))
    assert np.abs(w - 1).min() < 1e-6
    assert np.abs(stable.multipliers[1]) == pytest.approx(_largest_nontrivial(w), rel=1e-4)
    unstable = [c for c in pts if not c.stable]
    for c in (unstable[-1],):
        w = np.linalg.eigvals(_variational_monodromy(c.p, c.orbit.X[0], c.T))
        assert np.abs(w - 1).min() < 1e-5
        assert np.abs(c.multipliers[1]) == pytest.approx(_largest_nontrivial(w), rel=1e-5)
    assert np.abs(unstable[-1].multipliers[1]) > 50


def test_model_fold_of_cycles_joins_stable_and_unstable_branches(model_branch):
    """The stable cycle from the Hopf point ends in a fold of cycles (kind "fold"):
    stable before, unstable after, a second multiplier at 1 there (Jordan block:
    splitting ~sqrt(1e-10) from the location's tolerance, so 1e-3)."""
    end = lower_end(model_branch)
    assert end is not None and end.kind == "fold"
    fold = [s for s in model_branch.special if s.kind == "LPC"][0]
    i = fold.index
    assert model_branch.points[i].stable and not model_branch.points[i + 1].stable
    assert model_branch.points[i].p > fold.point.p < model_branch.points[i + 1].p
    assert abs(fold.point.multipliers[1] - 1) < 1e-3
    assert end.A == fold.point.p


def test_model_fold_is_where_integration_loses_the_stable_cycle(model_branch):
    """Integration at A_fold +- 1e-6 from the cycle at the fold (the package's numba RK4
    kernel, dt = 0.01: its truncation acts like a change of the field of ~dt^4 = 1e-8,
    far below the 1e-6 in A probed; 4000 time units): above, the trajectory stays on
    the cycle (n still swings by its full ~0.78 over the last 1000); below, it leaves
    through the fold's ghost (measured: last crossing of n = 1/2 at t ~ 1400,
    8 periods) and rests on an asymmetric state.  So the end of the stable cycle
    found by integration lies within 1e-6 of the located fold."""
    from granular_clock.model.kernels import rk4_grid_summary

    fold = [s for s in model_branch.special if s.kind == "LPC"][0].point
    A = np.array([fold.p + 1e-6, fold.p - 1e-6])
    dt = 0.01
    stats = rk4_grid_summary(fold.orbit.X[0].copy(), A, np.full(2, R), LAM, 1.0, dt,
                             int(4000 / dt), int(1000 / dt), 10)
    above, below = stats
    assert above[1] - above[0] > 0.7
    assert below[1] - below[0] < 1e-3 and abs(below[4] - 0.5) > 0.2


def test_start_from_integration_continues_to_the_same_fold(model_branch):
    """A cycle found by integration at A = 1.65 and followed down meets the same fold
    (located to |dp/ds| < 1e-9 both times: the A values agree to 1e-9)."""
    fold = [s for s in model_branch.special if s.kind == "LPC"][0].point
    branch = branch_from_integration(R, LAM, 1.65, A_min=1.5, A_max=2.0, direction=-1.0,
                                     period_max=195.0)
    folds = [s for s in branch.special if s.kind == "LPC"]
    assert folds and folds[0].point.p == pytest.approx(fold.p, abs=1e-9)
    assert branch.points[0].p == pytest.approx(1.65, abs=1e-12)
    assert abs(multipliers(model_problem(R, LAM), branch.points[0].orbit)[0] - 1) < 1e-8


def test_fold_curve_in_R_follows_the_fold_of_cycles(model_branch):
    """The fold of cycles continued from R = 3 to R = 3.1 (two-parameter curve): at
    R = 3 it is the branch's fold (the same point: 1e-12); at R = 3.1 the located
    point has a second multiplier at 1 (1e-3, Jordan block) and integration (RK4
    kernel, dt = 0.01, 4000 time units from that fold's cycle) keeps the cycle at
    A_fold + 1e-5 and loses it at A_fold - 1e-5."""
    from granular_clock.model.kernels import rk4_grid_summary
    from granular_clock.model.two_parameter import fold_curve

    fold = [s for s in model_branch.special if s.kind == "LPC"][0].point
    curve = fold_curve("R", np.array([3.0, 3.1]), {"lam": LAM}, fold)
    assert curve.q == [3.0, 3.1]
    assert curve.A[0] == pytest.approx(fold.p, abs=1e-12)
    assert curve.A[1] > curve.A[0] + 0.01  # the fold moves up with R (as the Hopf point)
    c31 = curve.cycles[1]
    assert abs(c31.multipliers[1] - 1) < 1e-3
    A31 = curve.A[1]
    stats = rk4_grid_summary(c31.orbit.X[0].copy(), np.array([A31 + 1e-5, A31 - 1e-5]),
                             np.full(2, 3.1), LAM, 1.0, 0.01, 400000, 100000, 10)
    assert stats[0, 1] - stats[0, 0] > 0.7
    assert stats[1, 1] - stats[1, 0] < 1e-3
