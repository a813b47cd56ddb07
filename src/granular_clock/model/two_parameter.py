"""Two-parameter curves of the model's bifurcations, over the raster phase diagram (Fig. 3b).

Curves in the plane (``q``, ``A``), where ``q`` is ``R`` (at fixed ``lam``) or
``lam`` (at fixed ``R``):

- **Hopf** and **pitchfork** of the symmetric state: for each ``q`` every root of
  the scalar functions of
  [`.continuation.all_symmetric_bifurcations`][granular_clock.model.continuation.all_symmetric_bifurcations]
  (closed-form coefficients, bracketed and refined: exact to ~1e-12);
- **Hopf** of the asymmetric pair: its branch continued in ``A`` at each ``q``
  ([`.continuation.continue_asymmetric`][granular_clock.model.continuation.continue_asymmetric]),
  Hopf points refined on it;
- **fold of cycles** (LPC): continued in ``q`` by steps.  At each new ``q`` the
  previous fold's cycle, moved a little to the stable side in ``A``, is corrected
  by collocation at fixed ``A`` and continued in ``A`` until the fold (located as
  in [`.cycle_branch`][granular_clock.model.cycle_branch]). The curve ends where that fails (the
  fold disappears, e.g. into a codimension-two point) or leaves the range.

**Codimension-two points** are marked where two sampled curves cross (piecewise
linear intersection), named by the pair (``hopf/pitchfork`` of the symmetric
state: where the Hopf curve meets the pitchfork, a Bogdanov-Takens-type point of
the symmetric state; ``LPC/hopf-asymmetric``: a fold of cycles ending on a Hopf
curve, a Bautin point), and where the fold curve's cycle shrinks to zero amplitude.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.collocation import correct, tangent_at
from granular_clock.model.continuation import (
    all_symmetric_bifurcations,
    asymmetric_bifurcations,
    continue_asymmetric,
)
from granular_clock.model.cycle_branch import CyclePoint, continue_cycles, weight
from granular_clock.model.model_cycles import model_problem

PARAMETERS = ("R", "lam")


@dataclass
class Curve:
    """One curve: ``q`` (the varied parameter) against ``A``, plus extra values."""

    kind: str
    q: list[float] = field(default_factory=list)
    A: list[float] = field(default_factory=list)
    extra: list[dict[str, float]] = field(default_factory=list)
    cycles: list[CyclePoint] = field(default_factory=list, repr=False)

    def to_dict(self) -> dict[str, object]:
        return {"kind": self.kind, "q": self.q, "A": self.A, "extra": self.extra}


@dataclass
class TwoParameterDiagram:
    """Curves in (``parameter``, ``A``) at ``fixed`` (``{"lam": ...}`` or ``{"R": ...}``)."""

    parameter: str
    fixed: dict[str, float]
    curves: list[Curve]
    codim2: list[dict[str, object]]
    raster: dict[str, object] | None = None

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"parameter": self.parameter, "fixed": self.fixed,
                                  "curves": [c.to_dict() for c in self.curves],
                                  "codim2": self.codim2}
        if self.raster is not None:
            out["raster"] = {k: np.asarray(v).tolist() for k, v in self.raster.items()}
        return out


def _rl(parameter: str, q: float, fixed: dict[str, float]) -> tuple[float, float]:
    return (q, fixed["lam"]) if parameter == "R" else (fixed["R"], q)


def symmetric_curves(parameter: str, values: NDArray[np.float64], fixed: dict[str, float]
                     ) -> list[Curve]:
    """Hopf and pitchfork curves of the symmetric state (one point per root per ``q``).

    A root of each kind is sorted into the ``k``-th curve of that kind by its rank
    in ``A`` at that ``q``.
    """
    curves: dict[tuple[str, int], Curve] = {}
    for q in values:
        R, lam = _rl(parameter, float(q), fixed)
        pts = all_symmetric_bifurcations(R, lam)
        for kind in ("hopf", "pitchfork"):
            same = sorted((p for p in pts if p.kind == kind), key=lambda p: -p.A)
            for k, p in enumerate(same):
                c = curves.setdefault((kind, k), Curve(f"{kind}-symmetric" + (f"-{k}" if k else
                                                                                "")))
                c.q.append(float(q))
                c.A.append(p.A)
                c.extra.append({"omega": p.omega} if kind == "hopf" else {})
    return list(curves.values())


def asymmetric_hopf_curve(parameter: str, values: NDArray[np.float64], fixed: dict[str, float],
                          A_range: tuple[float, float]) -> Curve:
    """The lowest Hopf point of the asymmetric pair at each ``q`` (where there is one)."""
    curve = Curve("hopf-asymmetric")
    for q in values:
        R, lam = _rl(parameter, float(q), fixed)
        branch = None
        for a in np.linspace(A_range[0], A_range[1], 8):
            branch = continue_asymmetric(R, lam, float(a), *A_range)
            if branch is not None:
                break
        if branch is None:
            continue
        hopf = [p for p in asymmetric_bifurcations(branch, R, lam) if p.kind == "hopf"]
        if hopf:
            h = min(hopf, key=lambda p: p.A)
            curve.q.append(float(q))
            curve.A.append(h.A)
            curve.extra.append({"omega": h.omega})
    return curve


def fold_curve(parameter: str, values: NDArray[np.float64], fixed: dict[str, float],
               start: CyclePoint, *, max_halvings: int = 7) -> Curve:
    """The fold of cycles followed along ``values`` (in order) from ``start``.

    Parameters
    ----------
    start : CyclePoint
        The located fold (with its tangent) at ``values[0]``.

    At each new ``q`` the previous fold's cycle is the predictor and its tangent
    (``dp/ds = 0``: along the cycle's critical direction) the arclength direction:
    the corrector then frees ``A`` and lands next to the new fold, which is located
    by continuing a few small steps in ``A`` (one way, then the other).  Where that
    fails the step in ``q`` is halved (up to ``max_halvings`` times per step), so
    the curve gets within ``step / 2^max_halvings`` of where the fold stops being
    found (``step`` the smallest spacing of ``values``: no step is made smaller).
    """
    curve = Curve("LPC")
    point = start
    targets = [float(q) for q in values]
    current = targets[0]
    # no step below the smallest sampling step / 2^max_halvings: near an end where the
    # fold's period diverges (a Bogdanov-Takens point) successes at ever smaller steps
    # would otherwise creep towards it without end
    floor = float(np.min(np.abs(np.diff(targets)))) / 2**max_halvings if len(targets) > 1 \
        else 0.0
    k = 0
    halvings = 0
    while k < len(targets):
        q = targets[k]
        found = _next_fold(parameter, q, fixed, point)
        if found is None:
            # the fold may still exist part of the way: halve the step (up to
            # max_halvings times for each step, never below the floor)
            if halvings >= max_halvings or k == 0 or abs(q - current) / 2 < floor:
                break
            targets.insert(k, 0.5 * (current + q))
            halvings += 1
            continue
        curve.q.append(q)
        curve.A.append(found.p)
        curve.extra.append({"period": found.T, "amplitude_n": float(found.amplitude[0])})
        curve.cycles.append(found)
        point, current = found, q
        k += 1
        halvings = 0
    return curve


def _next_fold(parameter: str, q: float, fixed: dict[str, float], point: CyclePoint
               ) -> CyclePoint | None:
    """The fold at ``q`` from the fold ``point`` at a nearby ``q`` (see
    [`fold_curve`][granular_clock.model.two_parameter.fold_curve])."""
    R, lam = _rl(parameter, q, fixed)
    problem = model_problem(R, lam)
    orbit, tangent = point.orbit, point.tangent
    w = weight(orbit)
    res = correct(problem, orbit, orbit, predictor=orbit, tangent=tangent, weight_T=w,
                  max_iter=20)
    if not res.converged:
        return None
    t = tangent_at(problem, res.orbit, tangent, weight_T=w)
    for direction in (t, t.flipped()):
        br = continue_cycles(problem, res.orbit, direction, p_min=res.orbit.p - 0.1,
                             p_max=res.orbit.p + 0.1, step=2e-4, max_step=2e-3,
                             max_steps=25, stop_on=("LPC",))
        lpc = [s for s in br.special if s.kind == "LPC"]
        if lpc:
            return lpc[0].point
    return None


def crossings(curves: list[Curve]) -> list[dict[str, object]]:
    """Points where two curves cross (piecewise-linear), and where a fold curve ends (at
    either end) with a vanishing cycle (amplitude below 1e-2): candidate
    codimension-two points."""
    out: list[dict[str, object]] = []
    for i, a in enumerate(curves):
        for b in curves[i + 1:]:
            qa, Aa, qb, Ab = map(np.asarray, (a.q, a.A, b.q, b.A))
            if qa.size < 2 or qb.size < 2:
                continue
            lo, hi = max(qa.min(), qb.min()), min(qa.max(), qb.max())
            if lo >= hi:
                continue
            grid = np.union1d(qa[(qa >= lo) & (qa <= hi)], qb[(qb >= lo) & (qb <= hi)])
            diff = np.interp(grid, qa, Aa) - np.interp(grid, qb, Ab)
            for k in np.nonzero(np.sign(diff[:-1]) * np.sign(diff[1:]) < 0)[0]:
                t = diff[k] / (diff[k] - diff[k + 1])
                q = grid[k] + t * (grid[k + 1] - grid[k])
                out.append({"curves": [a.kind, b.kind], "q": float(q),
                            "A": float(np.interp(q, qa, Aa))})
    for c in curves:
        if c.kind != "LPC" or not c.extra:
            continue
        for end in sorted({0, len(c.extra) - 1}):
            if c.extra[end].get("amplitude_n", 1.0) < 1e-2:
                out.append({"curves": ["LPC", "vanishing cycle"], "q": c.q[end],
                            "A": c.A[end], "period": c.extra[end].get("period")})
    return out


def curve_ends(parameter: str, values: NDArray[np.float64], fixed: dict[str, float],
               curves: list[Curve]) -> list[dict[str, object]]:
    """Ends of curves inside the sampled range.

    The symmetric Hopf curve ends where ``omega^2 = c2`` reaches 0 on it, so there
    ``c1 c2 = c3 = 0``: it meets the pitchfork curve (``c3 = 0``) in a
    Bogdanov-Takens point of the symmetric state, refined here by solving
    ``c2 = c3 = 0`` in (``q``, ``A``).  Other curves' ends are reported at their last
    sampled point (``"refined": False``): the point lies between it and the next
    sample.
    """
    from scipy.optimize import fsolve

    from granular_clock.model.equations import symmetric_characteristic_coefficients

    out: list[dict[str, object]] = []
    for c in curves:
        if len(c.q) < 2:
            continue
        for end in (0, -1):
            q = c.q[end]
            if not values[0] < q < values[-1]:
                continue
            if c.kind == "hopf-symmetric":
                def eqs(z: NDArray[np.float64]) -> NDArray[np.float64]:
                    R, lam = _rl(parameter, float(z[0]), fixed)
                    _, c2, c3 = symmetric_characteristic_coefficients(z[1], R, lam)
                    return np.array([float(c2), float(c3)])

                z, info, ok, _ = fsolve(eqs, [q, c.A[end]], full_output=True, xtol=1e-13)
                if ok == 1:
                    out.append({"curves": ["hopf-symmetric", "pitchfork-symmetric"],
                                "kind": "Bogdanov-Takens", "q": float(z[0]), "A": float(z[1]),
                                "refined": True})
                    continue
            out.append({"curves": [c.kind, "end"], "kind": "end of curve", "q": q, "A": c.A[end],
                        "refined": False})
    return out


def check_parameter(parameter: str) -> None:
    if parameter not in PARAMETERS:
        raise UserInputError(f"parameter must be one of {PARAMETERS}, got {parameter!r}")


def _raster(parameter: str, values: NDArray[np.float64], fixed: dict[str, float],
            A_range: tuple[float, float], n_A: int) -> dict[str, object]:
    """Regimes from the Fig. 1a start on the grid (as
    [`.phase_diagram`][granular_clock.model.phase_diagram])."""
    from granular_clock.model.phase_diagram import phase_diagram

    if parameter == "R":
        d = phase_diagram(lam=fixed["lam"], R_range=(float(values[0]), float(values[-1])),
                          A_range=A_range, n_R=len(values), n_A=n_A)
        return {"q": d.R, "A": d.A, "regime": d.regime}
    regimes = []
    for lam in values:
        d = phase_diagram(lam=float(lam), R_range=(fixed["R"], fixed["R"] + 1e-9),
                          A_range=A_range, n_R=2, n_A=n_A)
        regimes.append(d.regime[:, 0])
    return {"q": np.asarray(values, dtype=float), "A": np.linspace(*A_range, n_A),
            "regime": np.array(regimes).T}


def two_parameter_diagram(
    parameter: str, values: NDArray[np.float64], fixed: dict[str, float],
    A_range: tuple[float, float], *, base: float, raster_n_A: int = 0,
    raster_values: NDArray[np.float64] | None = None,
) -> TwoParameterDiagram:
    """All curves in (``parameter``, ``A``), the codimension-two points, optionally the raster.

    Parameters
    ----------
    parameter : {"R", "lam"}
    values : array
        Increasing values of ``parameter`` where the curves are sampled.
    fixed : dict
        The other parameter (``{"lam": 0.1}`` or ``{"R": 3.0}``).
    A_range : (float, float)
    base : float
        Value of ``parameter`` where the fold of cycles is first found (on the
        branch from the symmetric Hopf point); the fold curve is followed from
        there up and down through ``values``.
    raster_n_A : int
        ``A`` points of the raster phase diagram (0: none); its ``q`` grid is
        ``raster_values`` (default ``values``).
    """
    from granular_clock.model.equations import SYMMETRIC_STATE
    from granular_clock.model.model_cycles import branch_from_hopf

    check_parameter(parameter)
    values = np.asarray(values, dtype=float)
    if values.size < 2 or np.any(np.diff(values) <= 0):
        raise UserInputError(f"{parameter} values must be increasing, at least 2, got "
                             f"{values.tolist()!r}")
    curves = symmetric_curves(parameter, values, fixed)
    curves.append(asymmetric_hopf_curve(parameter, values, fixed, A_range))
    R, lam = _rl(parameter, base, fixed)
    hopf = [p for p in all_symmetric_bifurcations(R, lam) if p.kind == "hopf"]
    if hopf:
        h = max(hopf, key=lambda p: p.A)
        br = branch_from_hopf(R, lam, h.A, SYMMETRIC_STATE, A_min=A_range[0], A_max=A_range[1],
                              period_max=4 * 2 * np.pi / h.omega)
        lpc = [s for s in br.special if s.kind == "LPC"]
        if lpc:
            start = lpc[0].point
            up = fold_curve(parameter, np.concatenate([[base], values[values > base]]), fixed,
                            start)
            down = fold_curve(parameter, np.concatenate([[base], values[values < base][::-1]]),
                              fixed, start)
            fold = Curve("LPC", down.q[::-1] + up.q[1:], down.A[::-1] + up.A[1:],
                         down.extra[::-1] + up.extra[1:], down.cycles[::-1] + up.cycles[1:])
            curves.append(fold)
    codim2 = crossings(curves) + curve_ends(parameter, values, fixed, curves)
    raster = None
    if raster_n_A:
        grid = values if raster_values is None else np.asarray(raster_values, dtype=float)
        raster = _raster(parameter, grid, fixed, A_range, raster_n_A)
    return TwoParameterDiagram(parameter, dict(fixed), curves, codim2, raster)
