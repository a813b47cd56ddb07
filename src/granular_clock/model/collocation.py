"""Periodic orbits by orthogonal collocation (the discretisation used by AUTO and MatCont).

Why collocation and not multiple shooting: the cycles of the model live next to
saddles (the symmetric state, the asymmetric pair) and the continuation must
follow them into a homoclinic approach, where the period grows without bound and
the orbit is slow near the saddle and fast elsewhere.  Shooting there integrates
across a strongly expanding region (the monodromy's entries grow like
``exp(mu T)``) and its Newton matrices become ill-conditioned; collocation solves
a sparse, well-conditioned boundary-value problem whose mesh is moved to where the
orbit bends (the mesh adaptation below), it needs no integrator inside the Newton
loop, and its Floquet multipliers follow from the same linear algebra
(condensation of the collocation blocks, [`monodromy`][granular_clock.model.collocation.monodromy]).

Discretisation.  Time is rescaled to ``tau = t / T`` in ``[0, 1]``, so a cycle is a
solution of ``dx/dtau = T f(x, p)`` with ``x(0) = x(1)``.  A mesh
``0 = tau_0 < ... < tau_N = 1`` carries on each interval a polynomial of degree
``m`` ([`DEGREE`][granular_clock.model.collocation.DEGREE] = 4) given by its values at ``m + 1``
equally spaced nodes (the last node of an interval is the first of the next, the very last is the
first node again: periodicity is built in). The collocation equations hold at the ``m``
Gauss-Legendre points of each interval. With ``N`` intervals and dimension ``d`` the unknowns are
``N m d`` node values, the period ``T`` and the parameter ``p``; the equations are the ``N m d``
collocation equations, the integral phase condition ``int <x, x_ref'> dtau = 0`` and the
pseudo-arclength condition. The error at the mesh points is ``O(h^(2m))``.

Inner product of two functions on the mesh: ``int_0^1 <a, b> dtau`` by the Gauss
rule of each interval (exact for the piecewise polynomials' products up to degree
``2m - 1``).

All arrays of node values have shape ``(N m, d)``; the problem's ``f(x, p)`` and
``fx(x, p)`` take states of shape ``(..., d)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

#: Degree of the collocation polynomials (Gauss points per interval).
DEGREE = 4


def _basis(m: int) -> tuple[NDArray[np.float64], ...]:
    """Nodes, Gauss points/weights and Lagrange values/derivatives at the Gauss points."""
    nodes = np.linspace(0.0, 1.0, m + 1)
    g, w = np.polynomial.legendre.leggauss(m)
    gauss, weights = 0.5 * (g + 1.0), 0.5 * w
    val = np.empty((m, m + 1))
    der = np.empty((m, m + 1))
    for i in range(m + 1):
        others = np.delete(nodes, i)
        poly = np.poly1d(others, r=True) / np.prod(nodes[i] - others)
        val[:, i] = poly(gauss)
        der[:, i] = poly.deriv()(gauss)
    return nodes, gauss, weights, val, der


NODES, GAUSS, WEIGHTS, LVAL, LDER = _basis(DEGREE)


def lagrange_values(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lagrange basis of the interval nodes at local positions ``s`` in [0, 1]: (k, m+1)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.ones((s.size, DEGREE + 1))
    for i in range(DEGREE + 1):
        for j in range(DEGREE + 1):
            if i != j:
                out[:, i] *= (s - NODES[j]) / (NODES[i] - NODES[j])
    return out


def lagrange_derivatives(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Derivatives of the Lagrange basis at ``s``: (k, m+1)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.zeros((s.size, DEGREE + 1))
    for i in range(DEGREE + 1):
        for drop in range(DEGREE + 1):
            if drop == i:
                continue
            term = np.full(s.size, 1.0 / (NODES[i] - NODES[drop]))
            for j in range(DEGREE + 1):
                if j not in (i, drop):
                    term *= (s - NODES[j]) / (NODES[i] - NODES[j])
            out[:, i] += term
    return out


@dataclass(frozen=True)
class Problem:
    """A parameter-dependent vector field ``dx/dt = f(x, p)``.

    Attributes
    ----------
    f : callable ``(x (..., d), p float) -> (..., d)``
    fx : callable ``(x (..., d), p) -> (..., d, d)``, the Jacobian ``df/dx``
    dim : int
        ``d``.
    name : str
        Name of the parameter ``p`` (for messages and tables).
    fp : callable or None
        ``df/dp`` (same shape as ``f``); central differences when ``None``.
    """

    f: Callable[[NDArray[np.float64], float], NDArray[np.float64]]
    fx: Callable[[NDArray[np.float64], float], NDArray[np.float64]]
    dim: int
    name: str = "p"
    fp: Callable[[NDArray[np.float64], float], NDArray[np.float64]] | None = None

    def dfdp(self, x: NDArray[np.float64], p: float) -> NDArray[np.float64]:
        if self.fp is not None:
            return self.fp(x, p)
        h = 1e-6 * max(1.0, abs(p))
        return (self.f(x, p + h) - self.f(x, p - h)) / (2.0 * h)


@dataclass(frozen=True)
class Orbit:
    """A discretised periodic orbit (converged or a guess).

    Attributes
    ----------
    mesh : array, shape (N + 1,)
        ``0 = tau_0 < ... < tau_N = 1``.
    X : array, shape (N m, d)
        Node values; interval ``j`` has nodes ``X[j m : j m + m + 1]`` (cyclically).
    T : float
        Period.
    p : float
        Parameter.
    """

    mesh: NDArray[np.float64]
    X: NDArray[np.float64]
    T: float
    p: float

    @property
    def n_intervals(self) -> int:
        return self.mesh.size - 1

    def intervals(self, X: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Node values per interval, shape (N, m + 1, d)."""
        X = self.X if X is None else X
        N = self.n_intervals
        idx = (np.arange(N)[:, None] * DEGREE + np.arange(DEGREE + 1)[None, :]) % (N * DEGREE)
        return X[idx]

    def times(self) -> NDArray[np.float64]:
        """``tau`` of the nodes, shape (N m,)."""
        return node_times(self.mesh)

    def at_gauss(self, X: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Values at the Gauss points, shape (N, m, d)."""
        return np.einsum("ki,jid->jkd", LVAL, self.intervals(X))

    def derivative_at_gauss(self, X: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """``dx/dtau`` at the Gauss points, shape (N, m, d)."""
        h = np.diff(self.mesh)
        return np.einsum("ki,jid->jkd", LDER, self.intervals(X)) / h[:, None, None]

    def evaluate(self, tau: NDArray[np.float64], X: NDArray[np.float64] | None = None
                 ) -> NDArray[np.float64]:
        """The piecewise polynomial at ``tau`` (taken modulo 1), shape (k, d)."""
        tau = np.mod(np.asarray(tau, dtype=float), 1.0)
        j = np.clip(np.searchsorted(self.mesh, tau, side="right") - 1, 0, self.n_intervals - 1)
        s = (tau - self.mesh[j]) / np.diff(self.mesh)[j]
        return np.einsum("ki,kid->kd", lagrange_values(s), self.intervals(X)[j])

    def inner(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
        """``int_0^1 <a, b> dtau`` for node arrays ``a``, ``b`` (shape (N m, d))."""
        h = np.diff(self.mesh)
        return float(np.einsum("j,k,jkd,jkd->", h, WEIGHTS, self.at_gauss(a), self.at_gauss(b)))

    def inner_gradient(self, b_gauss: NDArray[np.float64]) -> NDArray[np.float64]:
        """Gradient of ``X -> int <x, b> dtau`` w.r.t. the node values, shape (N m, d).

        ``b_gauss`` is ``b`` at the Gauss points, shape (N, m, d).
        """
        h = np.diff(self.mesh)
        per = np.einsum("j,k,ki,jkd->jid", h, WEIGHTS, LVAL, b_gauss)
        N = self.n_intervals
        out = np.zeros_like(self.X)
        idx = (np.arange(N)[:, None] * DEGREE + np.arange(DEGREE + 1)[None, :]) % (N * DEGREE)
        np.add.at(out, idx, per)
        return out

    def amplitude(self, component: int = 0) -> float:
        """Half the peak-to-peak of one component.

        The extreme nodes are refined on a fine grid over their two neighbouring
        node gaps, then by the vertex of a parabola through the best three samples.
        """
        x = self.X[:, component]
        tau = self.times()
        k = x.size

        def extreme(i: int, sign: float) -> float:
            a, b = tau[(i - 1) % k], tau[(i + 1) % k]
            if b <= a:
                b += 1.0
            grid = np.linspace(a, b, 201)
            v = sign * self.evaluate(grid)[:, component]
            j = int(np.clip(np.argmax(v), 1, grid.size - 2))
            y0, y1, y2 = v[j - 1], v[j], v[j + 1]
            den = y0 - 2 * y1 + y2
            return sign * float(y1 - 0.125 * (y2 - y0) ** 2 / den if den < 0 else y1)

        return 0.5 * (extreme(int(np.argmax(x)), 1.0) - extreme(int(np.argmin(x)), -1.0))


@dataclass(frozen=True)
class Tangent:
    """Tangent of a branch: node part ``X`` (shape (N m, d)), ``T`` and ``p`` parts."""

    X: NDArray[np.float64]
    T: float
    p: float

    def flipped(self) -> Tangent:
        return Tangent(-self.X, -self.T, -self.p)


@lru_cache(maxsize=16)
def _pattern(N: int, d: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Row and column indices of the collocation blocks (N, m, m+1, d, d), flattened."""
    m = DEGREE
    jj, kk, ii, aa, bb = np.meshgrid(np.arange(N), np.arange(m), np.arange(m + 1),
                                     np.arange(d), np.arange(d), indexing="ij")
    rows = ((jj * m + kk) * d + aa).ravel()
    cols = ((((jj * m + ii) % (N * m)) * d) + bb).ravel()
    return rows, cols


def _jacobian(problem: Problem, orbit: Orbit):  # noqa: ANN202 - (residual, sparse blocks)
    """Collocation residual (N m d,) and its sparse Jacobian parts.

    Returns ``F``, the COO triplets of ``dF/dX`` and the columns ``dF/dT``, ``dF/dp``.
    """
    N, d = orbit.n_intervals, problem.dim
    h = np.diff(orbit.mesh)
    P = orbit.at_gauss()
    D = orbit.derivative_at_gauss()
    fP = problem.f(P, orbit.p)
    F = (D - orbit.T * fP).reshape(-1)
    J = problem.fx(P, orbit.p)  # (N, m, d, d)
    eye = np.eye(d)
    blocks = (LDER[None, :, :, None, None] / h[:, None, None, None, None] * eye
              - orbit.T * LVAL[None, :, :, None, None] * J[:, :, None, :, :])  # (N,m,m+1,d,d)
    rows, cols = _pattern(N, d)
    dT = -fP.reshape(-1)
    dp = -(orbit.T * problem.dfdp(P, orbit.p)).reshape(-1)
    return F, (blocks.ravel(), rows, cols), dT, dp, blocks


def _bordered(problem: Problem, orbit: Orbit, rows_extra: list[tuple[NDArray[np.float64], float,
                                                                      float]]):  # noqa: ANN202
    """Full sparse matrix: collocation rows plus extra rows ``(gradX, dT, dp)``."""
    from scipy.sparse import coo_matrix

    F, (vals, rows, cols), dT, dp, blocks = _jacobian(problem, orbit)
    n = F.size
    vals_l, rows_l, cols_l = [vals], [rows], [cols]
    r = np.arange(n)
    vals_l += [dT, dp]
    rows_l += [r, r]
    cols_l += [np.full(n, n), np.full(n, n + 1)]
    for k, (gX, gT, gp) in enumerate(rows_extra):
        g = np.concatenate([gX.ravel(), [gT, gp]])
        nz = np.nonzero(g)[0]
        vals_l.append(g[nz])
        rows_l.append(np.full(nz.size, n + k))
        cols_l.append(nz)
    size = n + 2
    A = coo_matrix((np.concatenate(vals_l), (np.concatenate(rows_l), np.concatenate(cols_l))),
                   shape=(n + len(rows_extra), size)).tocsc()
    return F, A, blocks


def _lu(A):  # noqa: ANN001, ANN202
    """Sparse LU in the natural order: the matrix is block-banded with a periodic corner
    and two dense rows and columns at the end, so eliminating in order keeps the fill to
    the last block column and the last two rows (faster than a fill-reducing order)."""
    from scipy.sparse.linalg import splu

    return splu(A, permc_spec="NATURAL")


@dataclass(frozen=True)
class NewtonResult:
    """Outcome of [`correct`][granular_clock.model.collocation.correct]; ``lu`` is the factorised
    matrix of the last iteration (with the arclength row it gives the branch's tangent,
    [`tangent_from_lu`][granular_clock.model.collocation.tangent_from_lu])."""

    orbit: Orbit
    converged: bool
    iterations: int
    residual: float
    lu: object = None


def correct(
    problem: Problem, guess: Orbit, reference: Orbit, *, predictor: Orbit | None = None,
    tangent: Tangent | None = None, weight_T: float = 1.0, max_iter: int = 12,
    tol: float = 1e-10,
) -> NewtonResult:
    """Newton's method on the collocation system plus phase and one more condition.

    Parameters
    ----------
    guess : Orbit
        Starting iterate (on the same mesh as ``reference``).
    reference : Orbit
        The phase condition is ``int <x, x_ref'> dtau = 0``.
    predictor, tangent : Orbit, Tangent, optional
        With both: pseudo-arclength ``<u - u_pred, t> = 0`` (inner product with
        weight ``weight_T`` on ``T``).  Without: the parameter is held at ``guess.p``.
    tol : float
        Convergence when the Newton update's largest component is below ``tol``.
    """
    ref_d = reference.derivative_at_gauss()
    phase_grad = reference.inner_gradient(ref_d)
    orbit = guess
    res = np.inf
    for it in range(1, max_iter + 1):
        phase = float(np.sum(phase_grad * orbit.X))
        if tangent is not None and predictor is not None:
            tgrad = orbit.inner_gradient(orbit.at_gauss(tangent.X))
            arc = (float(np.sum(tgrad * (orbit.X - predictor.X)))
                   + weight_T * tangent.T * (orbit.T - predictor.T) + tangent.p * (orbit.p
                                                                               - predictor.p))
            extra = [(phase_grad, 0.0, 0.0), (tgrad, weight_T * tangent.T, tangent.p)]
        else:
            arc = orbit.p - guess.p
            extra = [(phase_grad, 0.0, 0.0), (np.zeros_like(orbit.X), 0.0, 1.0)]
        F, A, _ = _bordered(problem, orbit, extra)
        G = np.concatenate([F, [phase, arc]])
        previous, res = res, float(np.abs(G).max())
        if not np.all(np.isfinite(G)):
            return NewtonResult(orbit, False, it, np.inf)
        if it >= 3 and res > previous:  # Newton is diverging: give up early
            return NewtonResult(orbit, False, it, res)
        try:
            lu = _lu(A)
            du = lu.solve(-G)
        except RuntimeError:  # singular matrix
            return NewtonResult(orbit, False, it, res)
        n = orbit.X.size
        orbit = replace(orbit, X=orbit.X + du[:n].reshape(orbit.X.shape), T=orbit.T + du[n],
                        p=orbit.p + du[n + 1])
        step = float(np.abs(du).max())
        if not np.isfinite(step) or orbit.T <= 0:
            return NewtonResult(orbit, False, it, np.inf)
        if step < tol:
            return NewtonResult(orbit, True, it, res, lu)
    return NewtonResult(orbit, False, max_iter, res)


def tangent_at(problem: Problem, orbit: Orbit, previous: Tangent | None, *,
               weight_T: float = 1.0) -> Tangent:
    """Unit tangent of the branch at a converged ``orbit``.

    Solves the bordered system whose last row is ``previous`` (so the sign
    continues the direction of travel); with ``previous=None`` the row is
    ``dp = 1`` (a start by integration, direction of increasing ``p``).
    """
    phase_grad = orbit.inner_gradient(orbit.derivative_at_gauss())
    if previous is None:
        last = (np.zeros_like(orbit.X), 0.0, 1.0)
    else:
        last = (orbit.inner_gradient(orbit.at_gauss(previous.X)), weight_T * previous.T,
                previous.p)
    F, A, _ = _bordered(problem, orbit, [(phase_grad, 0.0, 0.0), last])
    rhs = np.zeros(F.size + 2)
    rhs[-1] = 1.0
    v = _lu(A).solve(rhs)
    n = orbit.X.size
    t = Tangent(v[:n].reshape(orbit.X.shape), float(v[n]), float(v[n + 1]))
    norm = np.sqrt(orbit.inner(t.X, t.X) + weight_T * t.T**2 + t.p**2)
    return Tangent(t.X / norm, t.T / norm, t.p / norm)


def tangent_from_lu(orbit: Orbit, lu: object, *, weight_T: float = 1.0) -> Tangent:
    """Unit tangent from the last Newton matrix of a pseudo-arclength
    [`correct`][granular_clock.model.collocation.correct].

    That matrix is the linearised collocation, the phase condition against the
    step's reference cycle and the row of the previous tangent: solving it with
    right-hand side ``e_last`` gives the tangent of the branch, oriented along the
    previous one (the same system as [`tangent_at`][granular_clock.model.collocation.tangent_at] but
    for the phase reference, and without a second factorisation).
    """
    n = orbit.X.size
    rhs = np.zeros(n + 2)
    rhs[-1] = 1.0
    v = lu.solve(rhs)  # type: ignore[attr-defined]
    t = Tangent(v[:n].reshape(orbit.X.shape), float(v[n]), float(v[n + 1]))
    norm = np.sqrt(orbit.inner(t.X, t.X) + weight_T * t.T**2 + t.p**2)
    return Tangent(t.X / norm, t.T / norm, t.p / norm)


def monodromy(problem: Problem, orbit: Orbit) -> NDArray[np.float64]:
    """Monodromy matrix ``M`` (d, d) of the converged ``orbit``, from the collocation blocks.

    On each interval the linearised collocation equations ``sum_i B_ki dx_i = 0``
    give the end node in terms of the first one: ``dx_m = Phi_j dx_0``
    (condensation of the ``m`` inner unknowns).  ``M = Phi_{N-1} ... Phi_0`` maps a
    perturbation at ``tau = 0`` to ``tau = 1``: the discrete variational equation,
    as accurate as the orbit itself.
    """
    _, _, _, _, blocks = _jacobian(problem, orbit)
    N, m, d = orbit.n_intervals, DEGREE, problem.dim
    B = blocks.transpose(0, 1, 3, 2, 4)  # (N, k, a, i, b)
    C0 = B[:, :, :, 0, :].reshape(N, m * d, d)
    C1 = B[:, :, :, 1:, :].reshape(N, m * d, m * d)
    S = np.linalg.solve(C1, -C0)  # (N, m d, d): nodes 1..m in terms of node 0
    Phi = S[:, (m - 1) * d:, :]
    M = np.eye(d)
    for j in range(N):
        M = Phi[j] @ M
    return M


def multipliers(problem: Problem, orbit: Orbit) -> NDArray[np.complex128]:
    """Floquet multipliers (d,), the trivial one (closest to 1) first, then by modulus."""
    w = np.linalg.eigvals(monodromy(problem, orbit))
    k = int(np.argmin(np.abs(w - 1.0)))
    rest = np.delete(w, k)
    return np.concatenate([[w[k]], rest[np.argsort(-np.abs(rest))]])


def defect(problem: Problem, orbit: Orbit) -> float:
    """Largest relative residual ``|x' - T f(x)| / max|T f|`` at the interval midpoints
    and quarter points (not collocation points): an estimate of the discretisation error.
    """
    h = np.diff(orbit.mesh)
    s = np.array([0.25, 0.5, 0.75])
    Lv = lagrange_values(s)
    dL = lagrange_derivatives(s)
    V = orbit.intervals()
    x = np.einsum("ki,jid->jkd", Lv, V).reshape(-1, problem.dim)
    dx = (np.einsum("ki,jid->jkd", dL, V) / h[:, None, None]).reshape(-1, problem.dim)
    tf = orbit.T * problem.f(x, orbit.p)
    return float(np.abs(dx - tf).max() / max(np.abs(tf).max(), 1e-300))


def adapted_mesh(orbit: Orbit, n_intervals: int | None = None) -> NDArray[np.float64]:
    """A mesh that equidistributes ``|x^(m+1)|^(1/(m+1))`` (AUTO's criterion).

    ``x^(m)`` is constant on each interval; its jumps between neighbours estimate
    ``x^(m+1)``.  A floor of 1 % of the mean keeps intervals in the slow parts.
    """
    N = orbit.n_intervals if n_intervals is None else n_intervals
    h = np.diff(orbit.mesh)
    V = orbit.intervals()
    # m-th derivative of the interpolant: m! times the leading divided difference.
    coef = np.array([np.prod([1.0 / (NODES[i] - NODES[j]) for j in range(DEGREE + 1) if j != i])
                     for i in range(DEGREE + 1)]) * float(np.prod(np.arange(1, DEGREE + 1)))
    dm = np.einsum("i,jid->jd", coef, V) / h[:, None] ** DEGREE
    dm_next = np.roll(dm, -1, axis=0)
    dm_prev = np.roll(dm, 1, axis=0)
    h_next, h_prev = np.roll(h, -1), np.roll(h, 1)
    d1 = np.linalg.norm(dm_next - dm, axis=1) / (0.5 * (h + h_next))
    d0 = np.linalg.norm(dm - dm_prev, axis=1) / (0.5 * (h + h_prev))
    rho = (0.5 * (d0 + d1)) ** (1.0 / (DEGREE + 1))
    rho = rho + 0.01 * max(float(np.sum(rho * h)), 1e-300)
    cum = np.concatenate([[0.0], np.cumsum(rho * h)])
    cum /= cum[-1]
    new = np.interp(np.linspace(0.0, 1.0, N + 1), cum, orbit.mesh)
    new[0], new[-1] = 0.0, 1.0
    return new


def node_times(mesh: NDArray[np.float64]) -> NDArray[np.float64]:
    """``tau`` of the nodes of ``mesh`` (shape (N + 1,)), shape (N m,)."""
    h = np.diff(mesh)
    return (mesh[:-1, None] + h[:, None] * NODES[None, :DEGREE]).ravel()


def remesh(orbit: Orbit, mesh: NDArray[np.float64], *others: NDArray[np.float64]
           ) -> tuple[Orbit, list[NDArray[np.float64]]]:
    """``orbit`` (and other node arrays on its mesh) interpolated onto ``mesh``."""
    tau = node_times(mesh)
    return (Orbit(mesh, orbit.evaluate(tau), orbit.T, orbit.p),
            [orbit.evaluate(tau, Y) for Y in others])


def orbit_from_samples(t: NDArray[np.float64], y: NDArray[np.float64], period: float, p: float,
                       n_intervals: int) -> Orbit:
    """A guess on a uniform mesh from a sampled trajectory ``y(t)`` (k, d) over one period.

    ``t`` must start at 0 and cover ``[0, period]``; values are linearly interpolated.
    """
    mesh = np.linspace(0.0, 1.0, n_intervals + 1)
    tau = node_times(mesh)
    X = np.column_stack([np.interp(tau * period, t, y[:, i]) for i in range(y.shape[1])])
    return Orbit(mesh, X, float(period), float(p))
