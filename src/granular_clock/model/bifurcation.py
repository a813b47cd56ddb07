"""The bifurcation diagram in ``A``: fixed-point branches, the cycle, its end.

[`bifurcation_diagram`][granular_clock.model.bifurcation.bifurcation_diagram] assembles, at fixed
``R`` and ``lam``:

- the local bifurcations (Hopf and pitchfork of the symmetric state; Hopf and
  saddle-node of the asymmetric branches, see [`.continuation`][granular_clock.model.continuation]);
- the **cycle branches** by continuation ([`.model_cycles`][granular_clock.model.model_cycles]):
  from the symmetric state's Hopf point (largest ``A``) and from the asymmetric pair's Hopf points,
  stable and unstable, with periods and Floquet multipliers;
- the **lower transition** where the stable cycle from the symmetric Hopf point
  ends, with its ``kind`` read off that branch
  ([`.model_cycles.lower_end`][granular_clock.model.model_cycles.lower_end]: ``fold`` at a fold of
  cycles, ``homoclinic`` if the period diverges first...);
- the stable limit cycle measured by integration on the ``A`` grid of the rows
  (each step starts on the previous cycle), a cross-check of the branch;
- [`locate_lower_transition`][granular_clock.model.bifurcation.locate_lower_transition] (bisection
  by integration) and the period-law fits of
  [`fit_period_law`][granular_clock.model.bifurcation.fit_period_law] remain available: a fit of
  ``T = a + b ln(1/(A - A_c))`` (global, homoclinic-type: a cycle that comes close to a saddle
  object spends ``(1/mu) ln(1/delta)`` near it, ``mu`` its unstable rate) against
  ``T = a + b (A - A_c)^(-1/2)`` (saddle-node on the invariant circle, SNIC) and
  ``T = T_c - b (A - A_c)^(1/2)`` (saddle-node of cycles, "fold": finite period, a Floquet
  multiplier tending to +1). These fits do not decide the ``kind`` any more (they disagreed with the
  multipliers, issue 13); the diagram reports them for the stable cycles of the branch near its end.
- rows of regimes on a grid of ``A``: which attractors coexist there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.continuation import (
    BifurcationPoint,
    Branch,
    all_symmetric_bifurcations,
    asymmetric_bifurcations,
    check_range,
    continue_asymmetric,
    range_containing,
    symmetric_bifurcations,
)
from granular_clock.model.cycle_branch import CycleBranch
from granular_clock.model.cycles import CycleMeasurement, floquet_multipliers, measure_cycle
from granular_clock.model.equations import SYMMETRIC_STATE, ModelParams
from granular_clock.model.fixed_points import find_fixed_points
from granular_clock.model.model_cycles import lower_end

REGIMES = ("homogeneous", "periodic", "asymmetric")


@dataclass(frozen=True)
class PeriodScaling:
    """Period of the cycle against the distance ``delta = A - A_c`` to its end.

    Attributes
    ----------
    delta, period : arrays, shape (k,)
    log_fit : (a, b, rms) of ``T = a + b ln(1/delta)``
    sqrt_fit : (a, b, rms) of ``T = a + b delta^(-1/2)``
    fold_fit : (a, b, rms) of ``T = a - b delta^(1/2)`` (finite period ``a`` at
        a saddle-node of cycles)
    kind : {"homoclinic", "SNIC", "fold"}
        The law with the smallest rms residual.
    multipliers : array, shape (k,)
        Largest non-trivial Floquet multiplier at each ``delta`` (-> 1 at a fold
        of cycles, -> 0 for a stable cycle approaching a saddle homoclinic).
    """

    delta: NDArray[np.float64]
    period: NDArray[np.float64]
    log_fit: tuple[float, float, float]
    sqrt_fit: tuple[float, float, float]
    fold_fit: tuple[float, float, float]
    kind: str
    multipliers: NDArray[np.float64] | None = None

    def to_dict(self) -> dict[str, object]:
        return {
            "delta": self.delta.tolist(),
            "period": self.period.tolist(),
            "log_fit": dict(zip(("a", "b", "rms"), self.log_fit, strict=True)),
            "sqrt_fit": dict(zip(("a", "b", "rms"), self.sqrt_fit, strict=True)),
            "fold_fit": dict(zip(("a", "b", "rms"), self.fold_fit, strict=True)),
            "kind": self.kind,
            "floquet_multiplier": None if self.multipliers is None
            else self.multipliers.tolist(),
        }


@dataclass(frozen=True)
class LowerTransition:
    """Where the stable cycle ends as ``A`` decreases.

    Attributes
    ----------
    A : float
        Midpoint of the final bracket.
    bracket : (float, float)
        ``A`` just without / just with the cycle.
    kind : str
        From the cycle branch
        ([`.model_cycles.lower_end`][granular_clock.model.model_cycles.lower_end]): ``"fold"``,
        ``"homoclinic"``, ``"period-doubling"``, ``"torus"`` or ``"hopf"``; from the older bisection
        [`locate_lower_transition`][granular_clock.model.bifurcation.locate_lower_transition] the
        best period-law fit.
    cycle_state : array, shape (4,)
        A point of the cycle at the upper end of the bracket.
    scaling : PeriodScaling or None
    method : {"continuation", "integration"}
    period : float
        Period of the cycle where it ends (``nan`` if unknown).
    multipliers : complex array or None
        Floquet multipliers there (trivial first).
    """

    A: float
    bracket: tuple[float, float]
    kind: str
    cycle_state: NDArray[np.float64]
    scaling: PeriodScaling | None = None
    method: str = "integration"
    period: float = float("nan")
    multipliers: NDArray[np.complex128] | None = None

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"A": self.A, "bracket": list(self.bracket), "kind": self.kind,
                                  "method": self.method, "period": self.period}
        if self.multipliers is not None:
            out["multipliers"] = [[float(z.real), float(z.imag)] for z in self.multipliers]
        if self.scaling is not None:
            out["period_scaling"] = self.scaling.to_dict()
        return out


def fit_period_law(delta: NDArray[np.float64], period: NDArray[np.float64],
                   multipliers: NDArray[np.float64] | None = None) -> PeriodScaling:
    """Least-squares fits of the log, inverse-square-root and fold period laws."""
    delta = np.asarray(delta, dtype=float)
    period = np.asarray(period, dtype=float)
    fits = []
    for x in (np.log(1.0 / delta), delta**-0.5, -(delta**0.5)):
        X = np.column_stack([np.ones_like(x), x])
        coef, *_ = np.linalg.lstsq(X, period, rcond=None)
        rms = float(np.sqrt(np.mean((X @ coef - period) ** 2)))
        fits.append((float(coef[0]), float(coef[1]), rms))
    kind = ("homoclinic", "SNIC", "fold")[int(np.argmin([f[2] for f in fits]))]
    return PeriodScaling(delta, period, fits[0], fits[1], fits[2], kind, multipliers)


def _start_below_hopf(hopf: BifurcationPoint) -> NDArray[np.float64]:
    y = SYMMETRIC_STATE.copy()
    y[0] += 0.02
    y[1] -= 0.01
    return y


def follow_cycle(
    R: float, lam: float, A_values: NDArray[np.float64], *, y0: NDArray[np.float64] | None = None,
    variant: str = "relaxation", t_transient: float = 1500.0,
) -> list[CycleMeasurement]:
    """Measure the attractor along ``A_values``, each start on the previous cycle."""
    out = []
    y = y0
    for A in A_values:
        c = measure_cycle(ModelParams(float(A), R, lam, variant), y0=y, t_transient=t_transient)
        out.append(c)
        if c.periodic:
            y = c.final_state
    return out


def locate_lower_transition(
    R: float, lam: float, A_with: float, A_without: float, cycle_state: NDArray[np.float64], *,
    variant: str = "relaxation", tol: float = 1e-9, scaling_points: int = 8,
) -> LowerTransition:
    """Bisect between ``A_with`` (cycle exists) and ``A_without`` (it does not).

    Each trial starts on the cycle at the current upper end and steps down by a
    step that halves after every failure, so the bracket follows the cycle, not
    the (thinning) edge of its basin.  ``bracket[0]`` is the last failed trial
    (or ``A_without``).  Then the period
    is measured at ``A_c + delta`` for ``delta`` log-spaced from ``1e-6`` up to
    ``~3e-3`` (bounded by the initial bracket) and the period law fitted.
    """
    hi, lo = float(A_with), float(A_without)
    y = np.asarray(cycle_state, dtype=float)
    # Walk down from the cycle side with a step that halves on every failure: the
    # basin of the cycle thins near A_c, so a long jump from a cycle state can
    # land in the basin of the asymmetric states although the cycle still exists
    # (a false "no cycle"); short jumps from the nearest cycle do not.
    step = 0.5 * (hi - lo)
    while step > tol:
        trial = hi - step
        if trial <= lo:
            step *= 0.5
            continue
        c = measure_cycle(ModelParams(trial, R, lam, variant), y0=y, t_transient=1000.0,
                          n_periods=6, t_max=30000.0, period_rtol=1e-2)
        if c.periodic:  # still oscillating, with steady periods, after the transient
            hi, y = trial, c.final_state
        else:
            step *= 0.5
    lo = max(lo, hi - 2 * step)
    A_c = 0.5 * (hi + lo)
    scaling = None
    kind = "unknown"
    if scaling_points >= 3:
        top = min(3e-3, float(A_with) - A_c)
        deltas = np.logspace(np.log10(top), -6, scaling_points)
        periods, kept, mults = [], [], []
        ys = [y]
        # Follow upwards from the last cycle state: the nearest cycle is the best start.
        for d in deltas[::-1]:
            c = measure_cycle(ModelParams(A_c + d, R, lam, variant), y0=ys[-1],
                              t_transient=3000.0, n_periods=4, t_max=30000.0)
            if c.periodic:
                T, w = floquet_multipliers(ModelParams(A_c + d, R, lam, variant), c.final_state)
                periods.append(T)
                kept.append(d)
                mults.append(float(np.abs(w[1])))
                ys.append(c.final_state)
        if len(kept) >= 3:
            scaling = fit_period_law(np.array(kept), np.array(periods), np.array(mults))
            kind = scaling.kind
    return LowerTransition(A_c, (lo, hi), kind, y, scaling)


@dataclass
class BifurcationDiagram:
    """Everything [`bifurcation_diagram`][granular_clock.model.bifurcation.bifurcation_diagram]
    found (see the module docstring)."""

    R: float
    lam: float
    variant: str
    A: NDArray[np.float64]
    points: list[BifurcationPoint]
    branch: Branch | None
    cycles: list[CycleMeasurement | None]
    fixed_points: list[list]
    lower_transition: LowerTransition | None
    regimes: list[str] = field(default_factory=list)
    cycle_branches: dict[str, CycleBranch] = field(default_factory=dict)

    @property
    def hopf(self) -> list[BifurcationPoint]:
        return [p for p in self.points if p.kind == "hopf"]

    def rows(self) -> list[dict[str, object]]:
        """One row per ``A``: regime, stable fixed points, cycle amplitudes, period."""
        out = []
        for A, regime, cyc, fps in zip(self.A, self.regimes, self.cycles, self.fixed_points,
                                       strict=True):
            asym = [f for f in fps if f.kind == "asymmetric" and f.stable]
            row: dict[str, object] = {
                "A": float(A),
                "regime": regime,
                "symmetric_stable": bool(fps[0].stable),
                "asymmetry": float(abs(asym[0].state[0] - 0.5)) if asym else 0.0,
                "amplitude_n": cyc.amplitude_n if cyc is not None and cyc.periodic else 0.0,
                "amplitude_m": cyc.amplitude_m if cyc is not None and cyc.periodic else 0.0,
                "period": cyc.period if cyc is not None and cyc.periodic else None,
                "phase_lag": cyc.phase_lag if cyc is not None and cyc.periodic else None,
            }
            out.append(row)
        return out

    def to_dict(self) -> dict[str, object]:
        return {
            "R": self.R,
            "lam": self.lam,
            "variant": self.variant,
            "hopf": [{"A": p.A, "omega": p.omega, "branch": p.branch,
                      "period": 2 * np.pi / p.omega} for p in self.hopf],
            "bifurcations": [p.to_dict() for p in self.points],
            "lower_transition": None if self.lower_transition is None
            else self.lower_transition.to_dict(),
            "branches": self.rows(),
            "asymmetric_branch": None if self.branch is None else {
                "A": self.branch.A.tolist(),
                "n": self.branch.states[:, 0].tolist(),
                "m": self.branch.states[:, 1].tolist(),
                "stable": self.branch.stable.tolist(),
            },
            "cycle_branches": {name: b.to_dict() for name, b in self.cycle_branches.items()},
        }


def _scaling_from_branch(branch: CycleBranch, end_A: float, end_index: int
                         ) -> PeriodScaling | None:
    """Period law fits over the stable cycles within 3e-3 of the end (at least 3)."""
    pts = [c for c in branch.points[:end_index + 1] if c.stable and 0 < abs(c.p - end_A) <= 3e-3]
    if len(pts) < 3:
        return None
    delta = np.array([abs(c.p - end_A) for c in pts])
    period = np.array([c.T for c in pts])
    mult = np.array([float(np.abs(c.multipliers[1:]).max()) for c in pts])
    return fit_period_law(delta, period, mult)


def cycle_branches(R: float, lam: float, points: list[BifurcationPoint], A_min: float,
                   A_max: float, *, variant: str = "relaxation",
                   period_max: float | None = None) -> dict[str, CycleBranch]:
    """Cycle branches from the Hopf points: ``"symmetric"`` (from the symmetric state's
    largest Hopf ``A``) and ``"asymmetric"`` (from the lowest Hopf point of the
    asymmetric pair; the mirror branch is its image under the box exchange).

    Each is followed until it leaves ``[A_min, A_max]``, returns to a Hopf point,
    runs into a homoclinic orbit (period above ``period_max``, default 50 times the
    Hopf period) or fails.
    """
    from granular_clock.model.model_cycles import branch_from_hopf

    out: dict[str, CycleBranch] = {}
    for name in ("symmetric", "asymmetric"):
        hopf = [p for p in points if p.kind == "hopf" and p.branch == name]
        if not hopf:
            continue
        h = max(hopf, key=lambda p: p.A) if name == "symmetric" else min(hopf, key=lambda p: p.A)
        try:
            out[name] = branch_from_hopf(R, lam, h.A, h.state, A_min=A_min, A_max=A_max,
                                         variant=variant,
                                         period_max=period_max if period_max is not None
                                         else 50 * 2 * np.pi / h.omega)
        except UserInputError:
            continue  # a degenerate Hopf point: no branch
    return out


def bifurcation_diagram(
    R: float = 3.0, lam: float = 0.1, *, A_min: float | None = None, A_max: float | None = None,
    n_A: int = 41, variant: str = "relaxation", locate_transition: bool = True,
    scaling_points: int = 8, period_max: float | None = None,
) -> BifurcationDiagram:
    """Bifurcation diagram in ``A`` at fixed ``R``, ``lam`` (paper Fig. 3a).

    Parameters
    ----------
    R, lam : float
    A_min, A_max : float or None
        Range of ``A`` (``0 < A_min < A_max``).  If either is ``None``, every Hopf
        and pitchfork point of the symmetric state is found first
        ([`all_symmetric_bifurcations`][granular_clock.model.continuation.all_symmetric_bifurcations])
        and the range is
        [`.continuation.range_containing`][granular_clock.model.continuation.range_containing] them
        (``[0.85 A_first, 1.15 A_last]``); a limit given is kept.
    n_A : int
        Grid points for the regime rows (>= 2).
    variant : str
    locate_transition : bool
        Continue the cycle branches and read the lower transition off them.
    scaling_points : int
        Unused (kept for the callers of the bisection era).
    period_max : float or None
        Cycle branches stop as homoclinic approaches above this period (default 50
        times the period at their Hopf point).
    """
    del scaling_points
    if A_min is None or A_max is None:
        ModelParams(1.0, R, lam, variant)
        lo, hi = range_containing(all_symmetric_bifurcations(R, lam, variant=variant))
        A_min = lo if A_min is None else A_min
        A_max = hi if A_max is None else A_max
    ModelParams(A_min, R, lam, variant)  # validates R, lam, variant and A_min > 0
    check_range("A", A_min, A_max)
    if n_A < 2:
        raise UserInputError(f"n_A must be >= 2, got {n_A!r}")
    A = np.linspace(A_min, A_max, n_A)
    points = symmetric_bifurcations(R, lam, A_min, A_max, variant=variant)
    # Start the asymmetric continuation where asymmetric states exist (low A).
    branch = None
    for a_start in np.linspace(A_min, A_max, 12):
        branch = continue_asymmetric(R, lam, float(a_start), A_min, A_max, variant=variant)
        if branch is not None:
            break
    if branch is not None:
        points += asymmetric_bifurcations(branch, R, lam, variant=variant)
    points.sort(key=lambda p: p.A)
    fixed = [find_fixed_points(ModelParams(float(a), R, lam, variant)) for a in A]
    cycles: list[CycleMeasurement | None] = [None] * n_A
    lower = None
    branches: dict[str, CycleBranch] = {}
    sym_hopf = [p for p in points if p.kind == "hopf" and p.branch == "symmetric"]
    if locate_transition and variant == "relaxation":
        branches = cycle_branches(R, lam, points, A_min, A_max, variant=variant,
                                  period_max=period_max)
        sym = branches.get("symmetric")
        end = lower_end(sym) if sym is not None else None
        if sym is not None and end is not None:
            c = sym.points[end.index]
            nxt = sym.points[min(end.index + 1, len(sym.points) - 1)]
            lower = LowerTransition(end.A, (min(c.p, nxt.p), max(c.p, nxt.p)), end.kind,
                                    c.orbit.X[0].copy(), _scaling_from_branch(sym, end.A,
                                                                              end.index),
                                    "continuation", end.period, end.multipliers)
    if sym_hopf and variant == "relaxation":
        a_h = max(p.A for p in sym_hopf)
        below = np.nonzero(A < a_h)[0][::-1]
        y = _start_below_hopf(sym_hopf[-1])
        seen = False
        for i in below:
            measured = measure_cycle(ModelParams(float(A[i]), R, lam, variant), y0=y,
                                     t_transient=1500.0 if seen else 3000.0)
            cycles[i] = measured
            if measured.periodic:
                y = measured.final_state
                seen = True
            elif seen:
                break
    regimes = []
    for fps, cyc in zip(fixed, cycles, strict=True):
        found = []
        if fps[0].stable:
            found.append("homogeneous")
        if cyc is not None and cyc.periodic:
            found.append("periodic")
        if any(f.stable for f in fps[1:]):
            found.append("asymmetric")
        regimes.append("+".join(found) if found else "none")
    return BifurcationDiagram(R, lam, variant, A, points, branch, cycles, fixed, lower, regimes,
                              branches)
