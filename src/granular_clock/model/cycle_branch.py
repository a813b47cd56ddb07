"""Pseudo-arclength continuation of limit cycles in one parameter, and what branches do.

The cycles are discretised by orthogonal collocation
([`.collocation`][granular_clock.model.collocation], where the choice of collocation over shooting
is explained). A branch is started

- from a **Hopf point** ([`start_from_hopf`][granular_clock.model.cycle_branch.start_from_hopf]):
  the first cycle is the linear one ``x0 + eps Re(q exp(2 pi i tau))`` (``q`` the critical
  eigenvector), corrected with the pseudo-arclength condition along that direction;
- from a **cycle found by integration**
  ([`start_from_integration`][granular_clock.model.cycle_branch.start_from_integration]): one period
  of the trajectory is sampled onto the mesh and corrected at fixed parameter.

Along the branch ([`continue_cycles`][granular_clock.model.cycle_branch.continue_cycles]) every
point carries its period, amplitudes and Floquet multipliers (the trivial multiplier, closest to 1,
first). Special points are found by sign changes of test functions between two steps and located by
the secant method on the step length (each trial is a full corrector solve), to ``|test| < 1e-9``:

- ``LPC`` (fold of cycles): the parameter component of the tangent, ``dp/ds``;
  there a second multiplier reaches +1;
- ``PD`` (period doubling): ``prod (mu_i + 1)`` over the non-trivial multipliers;
- ``NS`` (Neimark-Sacker): ``prod_{i<j} (mu_i mu_j - 1)`` over the non-trivial
  ones, kept only if the pair at the located point is complex with modulus 1
  (otherwise it is a neutral saddle cycle and not reported).

A branch ends (``end``) when the parameter leaves its range (``"range"``), the
cycle shrinks to a point (``"hopf"``: amplitude below ``amplitude_floor``, the
branch has reached a Hopf point), the period exceeds ``period_max``
(``"homoclinic"``: the period grows without bound while the parameter converges,
see [`homoclinic_fit`][granular_clock.model.cycle_branch.homoclinic_fit]; also when the corrector
gives up on such an approach,
[`_homoclinic_signature`][granular_clock.model.cycle_branch._homoclinic_signature]: period grown by
half, and the branch parallel to the period axis or a multiplier above 1e6), the step budget is
spent (``"steps"``) or the corrector fails even with the smallest step (``"failed"``). A failure
before the first step is an error ([`UserInputError`][granular_clock.errors.UserInputError]).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.collocation import (
    Orbit,
    Problem,
    Tangent,
    adapted_mesh,
    correct,
    defect,
    multipliers,
    orbit_from_samples,
    remesh,
    tangent_at,
    tangent_from_lu,
)

#: A converged cycle whose defect (relative residual between collocation points) is
#: above this counts as under-resolved: the mesh is refined, or the branch stops.
MAX_DEFECT = 1e-6
#: ... and so does one whose trivial Floquet multiplier is further than this from 1
#: (a spurious solution of the discrete equations, seen near homoclinic orbits).
MAX_TRIVIAL_ERROR = 1e-2


@dataclass(frozen=True)
class CyclePoint:
    """One cycle of a branch.

    Attributes
    ----------
    p : float
        Parameter.
    T : float
        Period (model time units).
    amplitude : array, shape (d,)
        Half peak-to-peak of each component.
    multipliers : complex array, shape (d,)
        Floquet multipliers, the trivial one first, then by decreasing modulus.
    stable : bool
        Every non-trivial multiplier inside the unit circle.
    orbit : Orbit
        The discretised cycle.
    dp_ds : float
        Parameter component of the unit tangent.
    tangent : Tangent or None
        The unit tangent (direction of travel).
    """

    p: float
    T: float
    amplitude: NDArray[np.float64]
    multipliers: NDArray[np.complex128]
    stable: bool
    orbit: Orbit = field(repr=False)
    dp_ds: float = float("nan")
    tangent: Tangent | None = field(default=None, repr=False)


@dataclass(frozen=True)
class SpecialPoint:
    """A located bifurcation of cycles on a branch (``kind`` ``LPC``, ``PD`` or ``NS``)."""

    kind: str
    point: CyclePoint
    index: int

    def to_dict(self) -> dict[str, object]:
        pt = self.point
        return {"kind": self.kind, "p": pt.p, "T": pt.T, "index": self.index,
                "amplitude": pt.amplitude.tolist(),
                "multipliers": [[float(z.real), float(z.imag)] for z in pt.multipliers]}


@dataclass
class CycleBranch:
    """A continued branch of cycles.

    Attributes
    ----------
    points : list of CyclePoint
        In order of arclength.
    special : list of SpecialPoint
        ``index`` is the position in ``points`` after which the special point lies.
    end : str
        Why the branch stopped (module docstring).
    parameter : str
    homoclinic : dict or None
        [`homoclinic_fit`][granular_clock.model.cycle_branch.homoclinic_fit] of the last points when
        ``end == "homoclinic"``.
    """

    points: list[CyclePoint]
    special: list[SpecialPoint]
    end: str
    parameter: str = "p"
    homoclinic: dict[str, Any] | None = None

    @property
    def p(self) -> NDArray[np.float64]:
        return np.array([c.p for c in self.points])

    @property
    def T(self) -> NDArray[np.float64]:
        return np.array([c.T for c in self.points])

    @property
    def stable(self) -> NDArray[np.bool_]:
        return np.array([c.stable for c in self.points])

    @property
    def amplitude(self) -> NDArray[np.float64]:
        return np.array([c.amplitude for c in self.points])

    def rows(self) -> list[dict[str, object]]:
        """Table rows: parameter, period, amplitudes, stability, largest multiplier."""
        out: list[dict[str, object]] = []
        for c in self.points:
            nontrivial = c.multipliers[1:]
            out.append({self.parameter: c.p, "period": c.T,
                        **{f"amplitude_{i}": float(a) for i, a in enumerate(c.amplitude)},
                        "stable": c.stable,
                        "max_multiplier": float(np.abs(nontrivial).max()) if nontrivial.size
                        else 0.0})
        return out

    def to_dict(self) -> dict[str, object]:
        return {"parameter": self.parameter, "end": self.end,
                "p": self.p.tolist(), "period": self.T.tolist(),
                "amplitude": self.amplitude.tolist(), "stable": self.stable.tolist(),
                "multipliers": [[[float(z.real), float(z.imag)] for z in c.multipliers]
                                for c in self.points],
                "special": [s.to_dict() for s in self.special],
                "homoclinic": self.homoclinic}


def _point(problem: Problem, orbit: Orbit, tangent: Tangent | None) -> CyclePoint:
    mu = multipliers(problem, orbit)
    amp = np.array([orbit.amplitude(i) for i in range(problem.dim)])
    stable = bool(np.all(np.abs(mu[1:]) < 1.0))
    return CyclePoint(orbit.p, orbit.T, amp, mu, stable, orbit,
                      float("nan") if tangent is None else tangent.p, tangent)


def _tests(pt: CyclePoint) -> NDArray[np.float64]:
    """Test functions ``(LPC, PD, NS)`` at a point.

    NS uses only the complex pairs, ``prod (|mu|^2 - 1)``; a product over all pairs
    ``mu_i mu_j - 1`` would also vanish at neutral saddle cycles (``mu_i mu_j = 1``
    with real multipliers), which near a homoclinic orbit happen with one huge and
    one tiny, inaccurate multiplier.  A change in the number of complex pairs
    between two points is not a Neimark-Sacker point (the test is set to 1 at
    both then by the caller comparing ``n_complex``).
    """
    mu = pt.multipliers[1:]
    pd = float(np.real(np.prod(mu + 1.0)))
    pairs = mu[mu.imag > 1e-9 * np.maximum(np.abs(mu), 1e-300)]
    ns = float(np.prod(np.abs(pairs) ** 2 - 1.0)) if pairs.size else 1.0
    return np.array([pt.dp_ds, pd, ns, float(pairs.size)])


def _resolved(problem: Problem, orbit: Orbit) -> bool:
    """The mesh resolves the cycle: small defect and a trivial multiplier at 1."""
    if defect(problem, orbit) > MAX_DEFECT:
        return False
    return bool(abs(multipliers(problem, orbit)[0] - 1.0) < MAX_TRIVIAL_ERROR)


def weight(orbit: Orbit) -> float:
    """Weight of ``T`` in the arclength: relative changes of the period count."""
    return 1.0 / max(orbit.T, 1e-12) ** 2


def _step(problem: Problem, orbit: Orbit, tangent: Tangent, h: float, tol: float
          ) -> tuple[Orbit, Tangent] | None:
    w = weight(orbit)
    pred = replace(orbit, X=orbit.X + h * tangent.X, T=orbit.T + h * tangent.T,
                   p=orbit.p + h * tangent.p)
    res = correct(problem, pred, orbit, predictor=pred, tangent=tangent, weight_T=w, tol=tol)
    if not res.converged:
        return None
    return res.orbit, tangent_from_lu(res.orbit, res.lu, weight_T=w)


def _locate(problem: Problem, orbit: Orbit, tangent: Tangent, h: float, which: int,
            f0: float, f1: float, tol: float) -> tuple[CyclePoint, Orbit, Tangent] | None:
    """Secant (Illinois) on the step length for a zero of test function ``which``."""
    a, b, fa, fb = 0.0, h, f0, f1
    best = None
    side = 0
    for _ in range(40):
        c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        out = _step(problem, orbit, tangent, c, tol)
        if out is None:
            return best
        pt = _point(problem, out[0], out[1])
        fc = _tests(pt)[which]
        best = (pt, out[0], out[1])
        if abs(fc) < 1e-9 or abs(b - a) < 1e-13:
            return best
        if np.sign(fc) == np.sign(fb):
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
    return best


def continue_cycles(
    problem: Problem, orbit: Orbit, tangent: Tangent, *, p_min: float, p_max: float,
    step: float = 0.02, max_step: float = 0.05, min_step: float = 1e-7, max_steps: int = 400,
    period_max: float = np.inf, amplitude_floor: float = 1e-6, max_intervals: int = 320,
    tol: float = 1e-10, detect: bool = True, max_failures: int = 10,
    stop_on: tuple[str, ...] = (),
) -> CycleBranch:
    """Follow the branch through ``orbit`` along ``tangent`` (pseudo-arclength).

    Parameters
    ----------
    problem : Problem
    orbit, tangent : Orbit, Tangent
        A converged cycle and the unit tangent there (direction of travel).
    p_min, p_max : float
        Parameter range; the branch stops on leaving it.
    step, max_step, min_step : float
        Initial, largest and smallest arclength steps (the arclength measures the
        cycle in ``L2(0, 1)``, the period relative to itself and the parameter).
    max_steps : int
    period_max : float
        Stop (``end = "homoclinic"``) once the period exceeds this.
    amplitude_floor : float
        Stop (``end = "hopf"``) once every amplitude is below this.
    max_intervals : int
        The mesh is doubled (up to this) when a cycle's defect exceeds
        [`MAX_DEFECT`][granular_clock.model.cycle_branch.MAX_DEFECT].
    tol : float
        Newton tolerance (largest update component).
    detect : bool
        Locate LPC, PD and NS points.
    max_failures : int
        Consecutive failed steps (each halves the step) before the branch ends as
        ``"failed"``.
    stop_on : tuple of str
        Kinds of special points (``"LPC"``, ``"PD"``, ``"NS"``) after which to stop
        (``end`` is then that kind).
    """
    if not p_min < p_max:
        raise UserInputError(f"{problem.name} range must satisfy min < max, got "
                             f"[{p_min!r}, {p_max!r}]")
    points = [_point(problem, orbit, tangent)]
    special: list[SpecialPoint] = []
    h = step
    end = "steps"
    tests = _tests(points[0])
    failures = 0
    for _ in range(max_steps):
        out = _step(problem, orbit, tangent, h, tol)
        if out is not None and not _resolved(problem, out[0]):
            if orbit.n_intervals * 2 <= max_intervals:
                mesh = adapted_mesh(orbit, 2 * orbit.n_intervals)
                orbit, (tX,) = remesh(orbit, mesh, tangent.X)
                tangent = Tangent(tX, tangent.T, tangent.p)
                continue
            out = None
        if out is None:
            h *= 0.5
            failures += 1
            if h < min_step or failures > max_failures:
                end = "failed"
                break
            continue
        failures = 0
        new, new_t = out
        pt = _point(problem, new, new_t)
        new_tests = _tests(pt)
        if detect:
            for which, kind in enumerate(("LPC", "PD", "NS")):
                if which == 2 and tests[3] != new_tests[3]:
                    continue
                if tests[which] * new_tests[which] < 0:
                    found = _locate(problem, orbit, tangent, h, which, tests[which],
                                    new_tests[which], tol)
                    if found is None:
                        continue
                    sp = found[0]
                    if kind == "NS":
                        mu = sp.multipliers[1:]
                        crit = mu[np.argmin(np.abs(np.abs(mu) - 1.0))]
                        if abs(crit.imag) < 1e-6 or abs(abs(crit) - 1.0) > 1e-3:
                            continue  # not located on a complex pair of modulus 1
                    special.append(SpecialPoint(kind, sp, len(points) - 1))
        points.append(pt)
        if any(sp.kind in stop_on for sp in special):
            end = next(sp.kind for sp in special if sp.kind in stop_on)
            break
        tests = new_tests
        # move the mesh to where the new cycle bends, carry the tangent along
        mesh = adapted_mesh(new)
        orbit, (tX,) = remesh(new, mesh, new_t.X)
        tangent = Tangent(tX, new_t.T, new_t.p)
        h = min(max_step, 1.3 * h)
        if not p_min <= new.p <= p_max:
            end = "range"
            break
        if np.all(pt.amplitude < amplitude_floor):
            end = "hopf"
            break
        if new.T > period_max:
            end = "homoclinic"
            break
    if end in ("failed", "steps") and _homoclinic_signature(points):
        end = "homoclinic"
    branch = CycleBranch(points, special, end, problem.name)
    if end == "homoclinic":
        branch.homoclinic = homoclinic_fit(branch.p, branch.T)
    return branch


def _homoclinic_signature(points: list[CyclePoint], last: int = 8) -> bool:
    """The branch stopped while running into a homoclinic orbit: over the last points
    the period grew monotonically, by at least half its smallest value on the branch,
    and either the branch had turned (almost) parallel to the period axis
    (``|dp/ds| < 1e-3``) or its largest multiplier had passed ``1e6`` (the cycle
    passes a saddle closely; with a weak stable rate, ``lambda_s < lambda_u``, the
    parameter converges slowly, ``|p - p*| ~ delta^(1 + lambda_s/lambda_u)``, and
    ``dp/ds`` stays above 1e-3 until the computation stops).

    Near such an orbit the discrete problem loses accuracy (the monodromy's entries
    grow like ``exp(lambda_u T)``), so the branch usually stops before ``period_max``.
    """
    if len(points) < last:
        return False
    T = np.array([c.T for c in points[-last:]])
    T_min = min(c.T for c in points)
    near_saddle = float(np.abs(points[-1].multipliers).max()) > 1e6
    return bool(np.all(np.diff(T) > 0) and T[-1] > 1.5 * T_min
                and (abs(points[-1].dp_ds) < 1e-3 or near_saddle))


def homoclinic_fit(p: NDArray[np.float64], T: NDArray[np.float64]) -> dict[str, Any]:
    """Fit ``p = p_* + c exp(-T / b)`` to the cycles of a branch with ``T >= T_max / 2``.

    That is ``T = b ln(1/|p - p_*|) + const``: the period law near an orbit
    homoclinic to a saddle with real leading eigenvalues ``lambda_u > 0 > -lambda_s``:
    ``b = 1/lambda_u`` if ``lambda_s > lambda_u`` (attracting cycles), ``b = 1/lambda_s``
    if ``lambda_s < lambda_u`` (repelling ones; times the number of passages of the
    saddle per period in both cases).  ``b`` is found by a bounded scalar search
    (``[span/200, 20 span]``, ``span`` the fitted range of ``T``), ``p_*`` and ``c`` by
    linear least squares for each ``b``.  Only the points after the branch's last
    turn in ``p`` count (the law holds on one side of ``p_*``); at least the last 4
    points are used.

    Returns
    -------
    dict with ``p_star``, ``b``, ``rate`` (``1/b``), ``rms`` (in ``p``), ``T_max``,
    ``points`` (how many were fitted) and ``resolved``: ``False`` when ``b`` exceeds
    the fitted span of ``T`` (the exponential changes by less than a factor ``e``
    over the fitted cycles: ``p`` is nearly linear in ``T``, the cycles are not yet
    where the law holds and ``p_star`` means nothing) or sits at the lower bound.
    """
    from scipy.optimize import minimize_scalar

    p = np.asarray(p, dtype=float)
    T = np.asarray(T, dtype=float)
    # only the last stretch monotone in p (after the branch's last fold: the law
    # holds on one side of p_*)
    step = np.sign(np.diff(p))
    turns = np.nonzero(step[:-1] * step[1:] < 0)[0]
    if turns.size and p.size - (turns[-1] + 1) >= 4:
        p, T = p[turns[-1] + 1:], T[turns[-1] + 1:]
    keep = max(int(np.sum(T >= 0.5 * T.max())), 4)
    p, T = p[-keep:], T[-keep:]
    span = float(T.max() - T.min())

    def fit(b: float) -> tuple[float, NDArray[np.float64]]:
        X = np.column_stack([np.ones_like(T), np.exp(-(T - T.max()) / b)])
        coef, *_ = np.linalg.lstsq(X, p, rcond=None)
        return float(np.sqrt(np.mean((X @ coef - p) ** 2))), coef

    lo, hi = max(span, 1e-3) / 200.0, max(span, 1e-3) * 20.0
    res = minimize_scalar(lambda lb: fit(float(np.exp(lb)))[0], bounds=(np.log(lo), np.log(hi)),
                          method="bounded", options={"xatol": 1e-10})
    b = float(np.exp(res.x))
    rms, coef = fit(b)
    resolved = bool(1.01 * lo < b < span)
    return {"p_star": float(coef[0]), "b": b, "rate": 1.0 / b, "rms": rms,
            "T_max": float(T.max()), "points": keep, "resolved": resolved}


def start_from_hopf(problem: Problem, x0: NDArray[np.float64], p0: float, *,
                    n_intervals: int = 40, amplitude: float = 1e-3, tol: float = 1e-10
                    ) -> tuple[Orbit, Tangent]:
    """First cycle near a Hopf point ``(x0, p0)`` and the branch's tangent there.

    Parameters
    ----------
    x0 : array, shape (d,)
        The equilibrium at the Hopf point.
    amplitude : float
        ``L2`` size of the first cycle (its distance from ``x0``).

    Raises
    ------
    UserInputError
        If the Jacobian has no complex pair near the imaginary axis, or the first
        cycle does not converge.
    """
    x0 = np.asarray(x0, dtype=float)
    w, V = np.linalg.eig(problem.fx(x0, p0))
    cpx = np.nonzero(w.imag > 1e-9)[0]
    if cpx.size == 0:
        raise UserInputError(f"no Hopf point at {problem.name}={p0!r}: the Jacobian has no "
                             "complex pair")
    k = cpx[np.argmin(np.abs(w[cpx].real))]
    if abs(w[k].real) > 1e-6 * abs(w[k].imag):
        raise UserInputError(f"no Hopf point at {problem.name}={p0!r}: the nearest complex "
                             f"pair has real part {w[k].real:.3g}")
    omega = float(w[k].imag)
    q = V[:, k]
    mesh = np.linspace(0.0, 1.0, n_intervals + 1)
    base = Orbit(mesh, np.tile(x0, (n_intervals * 4, 1)), 2 * np.pi / omega, float(p0))
    tau = base.times()
    v = np.real(q[None, :] * np.exp(2j * np.pi * tau)[:, None])
    v /= np.sqrt(base.inner(v, v))
    t0 = Tangent(v, 0.0, 0.0)
    pred = replace(base, X=base.X + amplitude * v)
    res = correct(problem, pred, pred, predictor=pred, tangent=t0, weight_T=weight(base),
                  tol=tol)
    if not res.converged:
        raise UserInputError(f"the first cycle from the Hopf point at {problem.name}={p0!r} did "
                             f"not converge (residual {res.residual:.3g})")
    t1 = tangent_at(problem, res.orbit, t0, weight_T=weight(res.orbit))
    return res.orbit, t1


def start_from_integration(problem: Problem, y0: NDArray[np.float64], p: float, *,
                           n_intervals: int = 80, t_transient: float = 0.0,
                           period_guess: float | None = None, direction: float = 1.0,
                           tol: float = 1e-10, t_max: float = 1e5,
                           ) -> tuple[Orbit, Tangent]:
    """A cycle found by integration from ``y0``, corrected by collocation at fixed ``p``.

    After ``t_transient`` the trajectory is integrated to its next return to the
    hyperplane through the current point normal to the flow (the period), one
    period is sampled onto a uniform mesh and corrected by Newton at fixed ``p``;
    then the mesh is adapted and the cycle corrected again.

    Parameters
    ----------
    direction : float
        ``+1``: the tangent points towards increasing ``p``; ``-1`` decreasing.

    Raises
    ------
    UserInputError
        If the trajectory does not return (no cycle: it settles on a fixed point) or
        the corrector does not converge (the start is not near a cycle).
    """
    from scipy.integrate import solve_ivp

    fun = lambda _t, x: problem.f(x, p)  # noqa: E731
    jac = lambda _t, x: problem.fx(x, p)  # noqa: E731
    y = np.asarray(y0, dtype=float)
    if t_transient > 0:
        y = solve_ivp(fun, (0.0, t_transient), y, method="LSODA", jac=jac, rtol=1e-10,
                      atol=1e-12).y[:, -1]
    f0 = problem.f(y, p)
    speed = float(np.linalg.norm(f0))
    if speed < 1e-9:
        raise UserInputError(f"no cycle at {problem.name}={p!r}: the integration settled on a "
                             "fixed point")
    # returns to the hyperplane through y normal to the flow; a 4-D orbit may cross it
    # elsewhere too, so every upward crossing is collected and the nearest one to y kept
    t_min = 0.5 * period_guess if period_guess else 1e-3 / speed
    t_end = 1.5 * period_guess if period_guess else t_max

    def back(_t: float, x: NDArray[np.float64]) -> float:
        return float(f0 @ (x - y))

    back.direction = 1.0  # type: ignore[attr-defined]
    # the event search starts at t_min, off the hyperplane (started on it, with the
    # event function exactly 0 at t = 0, the root bracketing of solve_ivp can fail);
    # without a period guess it runs in windows of doubling length until three
    # returns are found (or t_max)
    t0 = t_min
    y_cur = solve_ivp(fun, (0.0, t_min), y, method="LSODA", jac=jac, rtol=1e-10,
                      atol=1e-12).y[:, -1]
    window = t_end - t_min if period_guess else 1.0 / speed
    found_t: list[float] = []
    found_y: list[NDArray[np.float64]] = []
    lo, hi = y_cur.copy(), y_cur.copy()
    while t0 < t_end and len(found_t) < 3:
        s = solve_ivp(fun, (t0, min(t0 + window, t_end)), y_cur, method="LSODA", jac=jac,
                      rtol=1e-10, atol=1e-12, events=back)
        found_t += s.t_events[0].tolist()
        found_y += list(s.y_events[0])
        lo, hi = np.minimum(lo, s.y.min(axis=1)), np.maximum(hi, s.y.max(axis=1))
        t0, y_cur = float(s.t[-1]), s.y[:, -1]
        window *= 2.0
        if period_guess:
            break
    if not found_t:
        raise UserInputError(f"no cycle at {problem.name}={p!r}: the trajectory from the start "
                             "does not return")
    gaps = np.linalg.norm(np.array(found_y) - y, axis=1)
    # the first return about as close as the closest (within a factor 10, or 1e-6 of
    # the orbit's size: returns after several periods are as close, to round-off,
    # but the period is the first of them)
    size = max(float(np.max(hi - lo)), 1e-12)
    k = int(np.nonzero(gaps <= max(10.0 * gaps.min(), 1e-6 * size))[0][0])
    T, gap = float(found_t[k]), float(gaps[k])
    path = solve_ivp(fun, (0.0, T), y, method="LSODA", jac=jac, rtol=1e-10, atol=1e-12,
                     dense_output=True).sol
    scale = max(float(np.ptp(path(np.linspace(0, T, 200)), axis=1).max()), 1e-12)
    if gap > 1e-2 * scale:
        raise UserInputError(f"the start at {problem.name}={p!r} is not near a cycle: its "
                             f"nearest return is {gap:.3g} away (orbit size {scale:.3g})")
    tt = np.linspace(0.0, T, 40 * n_intervals * 4 + 1)
    guess = orbit_from_samples(tt, path(tt).T, T, p, n_intervals)
    res = correct(problem, guess, guess, tol=tol, max_iter=20)
    if res.converged:
        mesh = adapted_mesh(res.orbit)
        o, _ = remesh(res.orbit, mesh)
        res = correct(problem, o, o, tol=tol, max_iter=20)
    if not res.converged or defect(problem, res.orbit) > MAX_DEFECT:
        raise UserInputError(f"the cycle found by integration at {problem.name}={p!r} did not "
                             f"converge under collocation with {n_intervals} intervals")
    t = tangent_at(problem, res.orbit, None, weight_T=weight(res.orbit))
    if np.sign(t.p) != np.sign(direction):
        t = t.flipped()
    return res.orbit, t
