"""Period-doubling (PD) and Neimark-Sacker (NS) points of cycle branches, on systems with
known answers (issue 13).

- **Moebius system** (PD in closed form): a planar cycle ``r' = r (1 - r^2)``,
  ``theta' = w = 1 + mu`` and a transverse plane ``(u, v)`` whose frame turns by half
  the cycle's angle: in ``(a, b) = Rot(-theta/2) (u, v)`` the linearisation is
  ``a' = mu a``, ``b' = -b``.  After one period ``T = 2 pi / w`` the frame has turned
  by ``pi``, so the multipliers are ``1``, ``exp(-2 T)`` (radial) and
  ``-exp(mu T)``, ``-exp(-T)``: a period doubling at exactly ``mu = 0``.  Written
  with ``cos theta = x``, ``sin theta = y`` on the cycle the field is polynomial.
- **Two Hopf normal forms** (NS in closed form): the same planar cycle and a second
  Hopf normal form ``w' = (nu + i Om) w - w |w|^2`` with ``nu = p + (r^2 - 1)/2``
  (``= p`` on the cycle): multipliers ``1``, ``exp(-2 T)`` and the complex pair
  ``exp(T (p +- i Om))``, ``T = 2 pi / (1 + p)``: a Neimark-Sacker point at exactly
  ``p = 0`` with angle ``2 pi Om``.
- **Roessler system** ``x' = -y - z, y' = x + a y, z' = b + z (x - c)``,
  ``a = b = 0.2``: the first period doubling of its cycle (near ``c = 2.83``), located
  independently here by brute force: the fixed point of the Poincare map on
  ``y = 0, x < 0`` by Newton with a central-difference Jacobian of DOP853 flows, and
  ``det(DP + I) = 0`` solved by the secant method in ``c``.

Mutation check (by hand, each on a copy of ``src`` run against this file):

- PD test function ``prod(mu + 1)`` -> ``prod(mu - 1)``: the Moebius and Roessler
  tests fail (no PD);
- NS test over the real multipliers instead of the complex pairs: the two-Hopf test
  fails (no NS);
- the names PD and NS swapped in the detection loop: all three branch tests fail;
- the secant location cut to one trial: all three fail (PD at ``mu = -3.5e-3``, NS
  rejected as off the unit circle, Roessler multiplier 5e-5 from -1).
- (the secant replaced by bisection: all pass, as they should: same zero.)
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granular_clock.model.collocation import Orbit, Problem, correct, node_times, tangent_at
from granular_clock.model.cycle_branch import continue_cycles, start_from_integration, weight

OM = 0.3


def _planar(X, Y, w):
    r2 = X * X + Y * Y
    return X * (1 - r2) - w * Y, Y * (1 - r2) + w * X


def _planar_jac(J, X, Y, w):
    r2 = X * X + Y * Y
    J[..., 0, 0] = 1 - r2 - 2 * X * X
    J[..., 0, 1] = -2 * X * Y - w
    J[..., 1, 0] = -2 * X * Y + w
    J[..., 1, 1] = 1 - r2 - 2 * Y * Y


def mobius_f(x, mu):
    X, Y, U, V = (x[..., i] for i in range(4))
    w, a, b = 1.0 + mu, 0.5 * (mu - 1.0), 0.5 * (mu + 1.0)
    return np.stack([*_planar(X, Y, w), -0.5 * w * V + a * U + b * (X * U + Y * V),
                     0.5 * w * U + a * V + b * (Y * U - X * V)], -1)


def mobius_fx(x, mu):
    X, Y, U, V = (x[..., i] for i in range(4))
    w, a, b = 1.0 + mu, 0.5 * (mu - 1.0), 0.5 * (mu + 1.0)
    J = np.zeros(x.shape + (4,))
    _planar_jac(J, X, Y, w)
    J[..., 2, :] = np.stack([b * U, b * V, a + b * X, -0.5 * w + b * Y], -1)
    J[..., 3, :] = np.stack([-b * V, b * U, 0.5 * w + b * Y, a - b * X], -1)
    return J


def mobius_fp(x, mu):
    X, Y, U, V = (x[..., i] for i in range(4))
    return np.stack([-Y, X, 0.5 * (U - V + X * U + Y * V), 0.5 * (U + V + Y * U - X * V)], -1)


def hopf2_f(x, p):
    X, Y, U, V = (x[..., i] for i in range(4))
    nu = p + 0.5 * (X * X + Y * Y - 1.0) - (U * U + V * V)
    return np.stack([*_planar(X, Y, 1.0 + p), nu * U - OM * V, nu * V + OM * U], -1)


def hopf2_fx(x, p):
    X, Y, U, V = (x[..., i] for i in range(4))
    nu = p + 0.5 * (X * X + Y * Y - 1.0) - (U * U + V * V)
    J = np.zeros(x.shape + (4,))
    _planar_jac(J, X, Y, 1.0 + p)
    J[..., 2, :] = np.stack([X * U, Y * U, nu - 2 * U * U, -2 * U * V - OM], -1)
    J[..., 3, :] = np.stack([X * V, Y * V, -2 * U * V + OM, nu - 2 * V * V], -1)
    return J


def hopf2_fp(x, p):
    X, Y, U, V = (x[..., i] for i in range(4))
    return np.stack([-Y, X, U, V], -1)


@pytest.mark.parametrize("f, fx, fp", [(mobius_f, mobius_fx, mobius_fp),
                                       (hopf2_f, hopf2_fx, hopf2_fp)])
def test_analytic_derivatives_of_the_test_systems(f, fx, fp):
    """The hand-written Jacobians and parameter derivatives against central differences
    (h = 1e-6 on O(1) polynomials: error ~h^2 = 1e-12, so 1e-8)."""
    rng = np.random.default_rng(3)
    x, p, h = rng.normal(size=(5, 4)), 0.17, 1e-6
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        np.testing.assert_allclose(fx(x, p)[..., j], (f(x + e, p) - f(x - e, p)) / (2 * h),
                                   atol=1e-8)
    np.testing.assert_allclose(fp(x, p), (f(x, p + h) - f(x, p - h)) / (2 * h), atol=1e-8)


def _branch(f, fx, fp, p0=-0.3, p_max=0.3):
    """The unit cycle (u = v = 0) at p0, corrected, then continued up to p_max."""
    problem = Problem(f, fx, 4, "p", fp)
    mesh = np.linspace(0.0, 1.0, 21)
    tau = node_times(mesh)
    X = np.column_stack([np.cos(2 * np.pi * tau), np.sin(2 * np.pi * tau), 0 * tau, 0 * tau])
    guess = Orbit(mesh, X, 2 * np.pi / (1 + p0), p0)
    res = correct(problem, guess, guess)
    assert res.converged
    tangent = tangent_at(problem, res.orbit, None, weight_T=weight(res.orbit))
    return continue_cycles(problem, res.orbit, tangent, p_min=p0 - 0.05, p_max=p_max,
                           step=0.05, max_step=0.1)


def test_period_doubling_of_the_moebius_system_is_located_at_mu_0():
    """One special point, a PD, at mu = 0 (the test function prod(mu_i + 1) is located
    to 1e-9 and has slope ~2 pi there: 1e-9 in mu), with a multiplier at -1; along
    the branch the multipliers are the closed-form ones (collocation error at 20
    intervals ~1e-10: 1e-7 relative); stable before, unstable after; no NS."""
    branch = _branch(mobius_f, mobius_fx, mobius_fp)
    assert branch.end == "range" and len(branch.points) > 5
    assert [s.kind for s in branch.special] == ["PD"]
    pd = branch.special[0]
    assert pd.point.p == pytest.approx(0.0, abs=1e-9)
    assert pd.point.T == pytest.approx(2 * np.pi, rel=1e-9)
    crit = pd.point.multipliers[np.argmin(np.abs(pd.point.multipliers + 1))]
    assert abs(crit + 1) < 1e-8
    for c in branch.points:
        T = 2 * np.pi / (1 + c.p)
        exact = np.sort([np.exp(-2 * T), -np.exp(c.p * T), -np.exp(-T)])
        got = np.sort(c.multipliers[1:].real)
        np.testing.assert_allclose(got, exact, rtol=1e-7, atol=1e-12)
        assert np.abs(c.multipliers[1:].imag).max() < 1e-9
        assert c.stable == (c.p < 0)
    i = pd.index
    assert branch.points[i].p < 0 < branch.points[i + 1].p


def test_neimark_sacker_of_two_hopf_normal_forms_is_located_at_p_0():
    """One special point, an NS, at p = 0 (to 1e-9), where the complex pair has modulus 1
    (1e-8) and angle 2 pi Om (1e-8); along the branch the pair is exp(T (p +- i Om))
    (1e-7 relative); stable before, unstable after; no PD."""
    branch = _branch(hopf2_f, hopf2_fx, hopf2_fp)
    assert branch.end == "range" and len(branch.points) > 5
    assert [s.kind for s in branch.special] == ["NS"]
    ns = branch.special[0].point
    assert ns.p == pytest.approx(0.0, abs=1e-9)
    pair = ns.multipliers[np.abs(ns.multipliers.imag) > 1e-6]
    assert pair.size == 2
    np.testing.assert_allclose(np.abs(pair), 1.0, atol=1e-8)
    assert np.abs(np.angle(pair)).max() == pytest.approx(2 * np.pi * OM, abs=1e-8)
    for c in branch.points:
        T = 2 * np.pi / (1 + c.p)
        z = np.exp(T * (c.p + 1j * OM))
        mu = c.multipliers[1:]
        top = mu[np.argmax(mu.imag)]
        assert top == pytest.approx(z, rel=1e-7)
        assert np.min(np.abs(mu - np.exp(-2 * T))) < 1e-9
        assert c.stable == (c.p < 0)


# ------------------------------------------------------------------------- Roessler
RA = RB = 0.2


def ross_f(x, c):
    X, Y, Z = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([-Y - Z, X + RA * Y, RB + Z * (X - c)], -1)


def ross_fx(x, c):
    X, Z = x[..., 0], x[..., 2]
    J = np.zeros(x.shape + (3,))
    J[..., 0, 1] = J[..., 0, 2] = -1.0
    J[..., 1, 0], J[..., 1, 1] = 1.0, RA
    J[..., 2, 0], J[..., 2, 2] = Z, X - c
    return J


def ross_fp(x, c):
    return np.stack([0 * x[..., 0], 0 * x[..., 0], -x[..., 2]], -1)


def _poincare(xz, c):
    """Return map to y = 0 (downwards, x < 0 there since y' = x) from (x, 0, z), and
    the return time; DOP853 at rtol = atol = 1e-12."""
    def rhs(_t, u):
        return [-u[1] - u[2], u[0] + RA * u[1], RB + u[2] * (u[0] - c)]

    def section(_t, u):
        return u[1]

    section.direction = -1.0
    section.terminal = True
    u1 = solve_ivp(rhs, (0, 1.0), [xz[0], 0.0, xz[1]], method="DOP853", rtol=1e-12,
                   atol=1e-12).y[:, -1]  # off the section first
    s = solve_ivp(rhs, (1.0, 20.0), u1, method="DOP853", rtol=1e-12, atol=1e-12,
                  events=section)
    return s.y_events[0][0][[0, 2]], s.t_events[0][0]


def _pd_test_brute(c, xz, h=1e-6):
    """det(DP + I) at the fixed point of the Poincare map (Newton, central differences)."""
    for _ in range(20):
        P, T = _poincare(xz, c)
        J = np.empty((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            J[:, j] = (_poincare(xz + e, c)[0] - _poincare(xz - e, c)[0]) / (2 * h)
        dx = np.linalg.solve(J - np.eye(2), xz - P)
        xz = xz + dx
        if np.abs(dx).max() < 1e-11:
            break
    return float(np.linalg.det(J + np.eye(2))), xz, T, np.linalg.eigvals(J)


def test_roessler_first_period_doubling_agrees_with_brute_force():
    """The branch of the cycle found by integration at c = 2.5, continued up in c, has
    one PD (a multiplier at -1 to 1e-6) and no NS before c = 3.2; its location agrees
    with the brute-force one to 1e-6 in c and the period with the return time to 1e-7
    relative.  Measured: they agree to 1.2e-9 in c (collocation 2.83244502786);
    the brute force's error is the central difference's, (integration error)/h +
    h^2 ~ 1e-7 in det(DP + I) whose slope in c is 0.66."""
    problem = Problem(ross_f, ross_fx, 3, "c", ross_fp)
    orbit, tangent = start_from_integration(problem, np.array([1.0, 1.0, 0.0]), 2.5,
                                            n_intervals=80, t_transient=500.0)
    branch = continue_cycles(problem, orbit, tangent, p_min=2.0, p_max=3.2, step=0.05,
                             max_step=0.1)
    assert [s.kind for s in branch.special] == ["PD"]
    pd = branch.special[0].point
    assert np.min(np.abs(pd.multipliers + 1)) < 1e-6
    assert branch.points[0].stable and not branch.points[-1].stable
    # independent location: start Newton from where the located cycle crosses y = 0, x < 0
    X = pd.orbit.evaluate(np.linspace(0, 1, 4001))
    below = np.nonzero((X[:-1, 1] > 0) & (X[1:, 1] <= 0) & (X[1:, 0] < 0))[0][0]
    xz = X[below + 1, [0, 2]]
    a, b = 2.82, 2.845
    ga, xz, _, _ = _pd_test_brute(a, xz)
    gb, xz, _, _ = _pd_test_brute(b, xz)
    assert ga > 0 > gb  # the brute-force test changes sign in the bracket
    for _ in range(20):
        c = b - gb * (b - a) / (gb - ga)
        gc, xz, T, _ = _pd_test_brute(c, xz)
        a, ga, b, gb = b, gb, c, gc
        if abs(b - a) < 1e-10:
            break
    assert pd.p == pytest.approx(b, abs=1e-6)
    assert pd.T == pytest.approx(T, rel=1e-7)
