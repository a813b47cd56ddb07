"""Continuation of fixed-point branches in ``A`` and their bifurcation points.

- Symmetric branch ``(1/2, 1/2, 1/4, 1/4)``: exists for all ``A``.  Its
  eigenvalues are ``-sign*lam`` (mode ``s_L + s_R``) and the roots of the cubic
  of
  [`symmetric_characteristic_coefficients`][granular_clock.model.equations.symmetric_characteristic_coefficients],
  so its **Hopf** points are the roots of ``c1 c2 - c3`` (with ``c2 > 0``, ``omega = sqrt(c2)``) and
  its **pitchfork** points (steady, symmetry-breaking) the roots of ``c3``; both are refined with
  ``scipy.optimize.brentq``.
- Asymmetric branches: pseudo-arclength continuation of the reduced system
  ``g(n, m; A) = 0`` (two equations, unknowns ``(n, m, A)``), so folds are passed.
  **Saddle-node** points are where ``dA/ds`` changes sign (refined by solving
  ``g = 0``, ``det dg/d(n,m) = 0``), **Hopf** points where the real part of a
  complex pair of the full 4x4 Jacobian changes sign (refined by ``brentq`` on
  the branch).  The mirror branch ``(1-n, 1-m)`` has the same points.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.equations import (
    SYMMETRIC_STATE,
    ModelParams,
    jacobian_array,
    symmetric_characteristic_coefficients,
)
from granular_clock.model.fixed_points import (
    eigen_sorted,
    find_fixed_points,
    full_state,
    newton_reduced,
    reduced_jacobian,
    reduced_residual,
)


@dataclass(frozen=True)
class BifurcationPoint:
    """A local bifurcation of a fixed-point branch.

    Attributes
    ----------
    kind : {"hopf", "pitchfork", "saddle-node"}
    A : float
        Parameter value.
    branch : {"symmetric", "asymmetric"}
    state : array, shape (4,)
        The fixed point there (one of the mirror pair for asymmetric ones).
    omega : float
        Imaginary part of the critical pair (Hopf only, else ``nan``); the
        emerging cycle has period ``2 pi / omega``.
    eigenvalues : complex array, shape (4,)
    """

    kind: str
    A: float
    branch: str
    state: NDArray[np.float64]
    omega: float = float("nan")
    eigenvalues: NDArray[np.complex128] | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"kind": self.kind, "A": float(self.A), "branch": self.branch,
                                  "state": [float(v) for v in self.state]}
        if self.kind == "hopf":
            out["omega"] = float(self.omega)
            out["period"] = float(2 * np.pi / self.omega)
        if self.eigenvalues is not None:
            out["eigenvalues"] = [[float(z.real), float(z.imag)] for z in self.eigenvalues]
        return out


def _eig(state: NDArray[np.float64], A: float, R: float, lam: float, sign: float):  # noqa: ANN202
    return eigen_sorted(jacobian_array(state, A, R, lam, sign))[0]


def symmetric_bifurcations(
    R: float, lam: float, A_min: float, A_max: float, *, variant: str = "relaxation",
    samples: int = 2001,
) -> list[BifurcationPoint]:
    """Hopf and pitchfork points of the symmetric state for ``A`` in ``[A_min, A_max]``."""
    from scipy.optimize import brentq

    sign = ModelParams(A_min, R, lam, variant).relaxation_sign
    A = np.linspace(A_min, A_max, samples)

    def hopf_fn(a: float) -> float:
        c1, c2, c3 = symmetric_characteristic_coefficients(a, R, lam, sign)
        return float(c1 * c2 - c3)

    def pitch_fn(a: float) -> float:
        return float(symmetric_characteristic_coefficients(a, R, lam, sign)[2])

    points: list[BifurcationPoint] = []
    c1, c2, c3 = symmetric_characteristic_coefficients(A, R, lam, sign)
    for kind, values, fn in (("hopf", c1 * c2 - c3, hopf_fn), ("pitchfork", c3, pitch_fn)):
        idx = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]
        for i in idx:
            a = brentq(fn, A[i], A[i + 1], xtol=1e-14, rtol=1e-14)
            c1a, c2a, _ = symmetric_characteristic_coefficients(a, R, lam, sign)
            if kind == "hopf" and c2a <= 0:
                continue  # c1 c2 = c3 with c2 < 0 is a neutral saddle, not a Hopf point
            w = _eig(SYMMETRIC_STATE, a, R, lam, sign)
            omega = float(np.sqrt(c2a)) if kind == "hopf" else float("nan")
            points.append(BifurcationPoint(kind, float(a), "symmetric", SYMMETRIC_STATE.copy(),
                                           omega, w))
    return sorted(points, key=lambda p: p.A)


def all_symmetric_bifurcations(R: float, lam: float, *, variant: str = "relaxation",
                               A_low: float = 1e-2, A_high: float = 1e2, samples: int = 20001
                               ) -> list[BifurcationPoint]:
    """Every Hopf and pitchfork point of the symmetric state for ``A`` in ``[A_low, A_high]``.

    The scalar functions ``c1 c2 - c3`` (Hopf, with ``c2 > 0``) and ``c3``
    (pitchfork) of the symmetric block's characteristic polynomial are sampled on a
    logarithmic grid of ``samples`` points (spacing 0.05 % in ``A``), their sign
    changes bracketed and refined by ``brentq``.  A pair of roots closer than the
    grid spacing would be missed; the default range ``[0.01, 100]`` covers every
    ``A`` where ``F0 = exp(-(1 + R)/(4 A))`` is neither ~0 nor ~1 for ``R`` up to ~10.
    """
    from scipy.optimize import brentq

    sign = ModelParams(A_low, R, lam, variant).relaxation_sign
    A = np.geomspace(A_low, A_high, samples)
    c1, c2, c3 = symmetric_characteristic_coefficients(A, R, lam, sign)
    points: list[BifurcationPoint] = []

    def hopf_fn(a: float) -> float:
        c1, c2, c3 = symmetric_characteristic_coefficients(a, R, lam, sign)
        return float(c1 * c2 - c3)

    def pitch_fn(a: float) -> float:
        return float(symmetric_characteristic_coefficients(a, R, lam, sign)[2])

    for kind, values, fn in (("hopf", c1 * c2 - c3, hopf_fn), ("pitchfork", c3, pitch_fn)):
        for i in np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]:
            a = brentq(fn, A[i], A[i + 1], xtol=1e-14, rtol=1e-14)
            c2a = symmetric_characteristic_coefficients(a, R, lam, sign)[1]
            if kind == "hopf" and c2a <= 0:
                continue
            w = _eig(SYMMETRIC_STATE, a, R, lam, sign)
            omega = float(np.sqrt(c2a)) if kind == "hopf" else float("nan")
            points.append(BifurcationPoint(kind, float(a), "symmetric", SYMMETRIC_STATE.copy(),
                                           omega, w))
    return sorted(points, key=lambda p: p.A)


def range_containing(points: list[BifurcationPoint], *, margin: float = 0.15,
                     default: tuple[float, float] = (1.2, 2.2)) -> tuple[float, float]:
    """``A`` limits containing every point: ``[(1 - margin) A_first, (1 + margin) A_last]``.

    ``default`` when there are no points.  The lower margin leaves room for what
    lies below the symmetric state's points (the asymmetric states' Hopf point and
    the end of the cycle lie below the pitchfork at ``R = 3``).
    """
    if not points:
        return default
    lo = min(p.A for p in points)
    hi = max(p.A for p in points)
    return (1.0 - margin) * lo, (1.0 + margin) * hi


def hopf_line(R: NDArray[np.float64], lam: float, A_min: float, A_max: float,
              *, samples: int = 1201) -> NDArray[np.float64]:
    """Analytic Hopf line of the symmetric state: for each ``R`` the largest Hopf ``A``.

    Returns an array of shape ``(len(R),)``, ``nan`` where there is none in range.
    """
    out = np.full(len(R), np.nan)
    for i, r in enumerate(R):
        pts = [p for p in symmetric_bifurcations(float(r), lam, A_min, A_max, samples=samples)
               if p.kind == "hopf"]
        if pts:
            out[i] = max(p.A for p in pts)
    return out


@dataclass(frozen=True)
class Branch:
    """A continued branch of asymmetric fixed points (one of the mirror pair).

    Attributes
    ----------
    A : array, shape (k,)
    states : array, shape (k, 4)
    eigenvalues : complex array, shape (k, 4), sorted by decreasing real part
    stable : bool array, shape (k,)
    """

    A: NDArray[np.float64]
    states: NDArray[np.float64]
    eigenvalues: NDArray[np.complex128]
    stable: NDArray[np.bool_]


def _dg_dA(x: NDArray[np.float64], R: float) -> NDArray[np.float64]:
    h = 1e-7 * max(1.0, abs(x[2]))
    return (reduced_residual(x[:2], x[2] + h, R) - reduced_residual(x[:2], x[2] - h, R)) / (2 * h)


def _extended_jacobian(x: NDArray[np.float64], R: float) -> NDArray[np.float64]:
    return np.column_stack([reduced_jacobian(x[:2], x[2], R), _dg_dA(x, R)])


def continue_asymmetric(
    R: float, lam: float, A_start: float, A_min: float, A_max: float, *,
    variant: str = "relaxation", step: float = 0.01, max_steps: int = 4000,
) -> Branch | None:
    """Pseudo-arclength continuation of the asymmetric branch found at ``A_start``.

    The branch with the smaller ``n`` is followed in both directions until it
    leaves ``[A_min, A_max]``, reaches the symmetric point (a pitchfork) or leaves
    the unit square.  Returns ``None`` if there is no asymmetric fixed point at
    ``A_start``.
    """
    params = ModelParams(A_start, R, lam, variant)
    fps = [f for f in find_fixed_points(params) if f.kind == "asymmetric"]
    if not fps:
        return None
    x0 = np.array([fps[0].state[0], fps[0].state[1], A_start])
    pieces = []
    for direction in (-1.0, 1.0):
        xs = [x0.copy()]
        J = _extended_jacobian(x0, R)
        tangent = np.linalg.svd(J)[2][-1]
        tangent *= direction * np.sign(tangent[2]) if tangent[2] != 0 else direction
        x = x0.copy()
        h = step
        for _ in range(max_steps):
            pred = x + h * tangent
            y = pred.copy()
            ok = False
            for _it in range(20):
                G = np.concatenate([reduced_residual(y[:2], y[2], R), [tangent @ (y - pred)]])
                JJ = np.vstack([_extended_jacobian(y, R), tangent])
                dy = np.linalg.solve(JJ, -G)
                y += dy
                if np.linalg.norm(dy) < 1e-12:
                    ok = True
                    break
            if not ok or not np.all(np.isfinite(y)):
                h *= 0.5
                if h < 1e-6:
                    break
                continue
            new_t = np.linalg.svd(_extended_jacobian(y, R))[2][-1]
            if new_t @ tangent < 0:
                new_t = -new_t
            x, tangent = y, new_t
            xs.append(x.copy())
            h = min(step, h * 1.5)
            if not (A_min <= x[2] <= A_max) or np.any(x[:2] < 0) or np.any(x[:2] > 1):
                break
            if np.linalg.norm(x[:2] - 0.5) < 2 * step:
                break
        pieces.append(np.array(xs))
    pts = np.vstack([pieces[0][::-1], pieces[1][1:]])
    keep = (pts[:, 2] >= A_min) & (pts[:, 2] <= A_max)
    pts = pts[keep]
    sign = params.relaxation_sign
    states = full_state(pts[:, :2])
    eig = np.array([_eig(s, a, R, lam, sign) for s, a in zip(states, pts[:, 2], strict=True)])
    return Branch(pts[:, 2], states, eig, eig[:, 0].real < 0)


def asymmetric_bifurcations(branch: Branch, R: float, lam: float, *,
                            variant: str = "relaxation") -> list[BifurcationPoint]:
    """Saddle-node and Hopf points along a continued asymmetric branch."""
    from scipy.optimize import brentq, fsolve

    sign = ModelParams(1.0, R, lam, variant).relaxation_sign
    points: list[BifurcationPoint] = []
    dA = np.diff(branch.A)
    for i in map(int, np.nonzero(dA[:-1] * dA[1:] < 0)[0]):
        guess = np.array([*branch.states[i + 1, :2], branch.A[i + 1]])

        def fold(x: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.append(reduced_residual(x[:2], x[2], R),
                             np.linalg.det(reduced_jacobian(x[:2], x[2], R)))

        x = fsolve(fold, guess, xtol=1e-13)
        st = full_state(x[:2])
        points.append(BifurcationPoint("saddle-node", float(x[2]), "asymmetric", st,
                                       eigenvalues=_eig(st, x[2], R, lam, sign)))

    def complex_real(eigs: NDArray[np.complex128]) -> float:
        cpx = eigs[np.abs(eigs.imag) > 1e-10]
        return float(cpx.real.max()) if cpx.size else np.nan

    re = np.array([complex_real(e) for e in branch.eigenvalues])
    for i in range(len(re) - 1):
        if not (np.isfinite(re[i]) and np.isfinite(re[i + 1]) and re[i] * re[i + 1] < 0):
            continue
        if (branch.A[i + 1] - branch.A[i]) == 0:
            continue

        def at(a: float, i: int = i) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
            t = (a - branch.A[i]) / (branch.A[i + 1] - branch.A[i])
            guess = (1 - t) * branch.states[i, :2] + t * branch.states[i + 1, :2]
            root, _ = newton_reduced(guess[None, :], a, R)
            st = full_state(root[0])
            return st, _eig(st, a, R, lam, sign)

        a0, a1 = sorted((branch.A[i], branch.A[i + 1]))
        a = brentq(lambda a: complex_real(at(a)[1]), a0, a1, xtol=1e-13)
        st, w = at(a)
        omega = float(np.abs(w[np.argmin(np.abs(w.real))].imag))
        points.append(BifurcationPoint("hopf", float(a), "asymmetric", st, omega, w))
    return sorted(points, key=lambda p: p.A)


def check_range(name: str, lo: float, hi: float) -> None:
    """``lo < hi`` or a [`UserInputError`][granular_clock.errors.UserInputError] naming the
    range."""
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise UserInputError(f"{name} range must satisfy min < max, got [{lo!r}, {hi!r}]")
