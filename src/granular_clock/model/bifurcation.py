"""The bifurcation diagram in ``A``: fixed-point branches, the cycle, its end.

:func:`bifurcation_diagram` assembles, at fixed ``R`` and ``lam``:

- the local bifurcations (Hopf and pitchfork of the symmetric state; Hopf and
  saddle-node of the asymmetric branches, see :mod:`.continuation`);
- the stable limit cycle, followed by integration downwards in ``A`` from just
  below the symmetric Hopf point (each step starts on the previous cycle);
- the **lower transition** where that cycle disappears
  (:func:`locate_lower_transition`, bisection in ``A``), and the law by which the
  period grows as it is approached (:func:`period_scaling`): a fit of
  ``T = a + b ln(1/(A - A_c))`` (global, homoclinic-type: a cycle that comes
  close to a saddle object spends ``(1/mu) ln(1/delta)`` near it, ``mu`` its
  unstable rate) against ``T = a + b (A - A_c)^(-1/2)`` (saddle-node on the
  invariant circle, SNIC) and ``T = T_c - b (A - A_c)^(1/2)`` (saddle-node of
  cycles, "fold": finite period, a Floquet multiplier tending to +1).  The best
  fit names the ``kind``; the Floquet multipliers are reported as evidence.
- rows of regimes on a grid of ``A``: which attractors coexist there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from granular_clock.model.continuation import (
    BifurcationPoint,
    Branch,
    asymmetric_bifurcations,
    check_range,
    continue_asymmetric,
    symmetric_bifurcations,
)
from granular_clock.model.cycles import CycleMeasurement, floquet_multipliers, measure_cycle
from granular_clock.model.equations import SYMMETRIC_STATE, ModelParams
from granular_clock.model.fixed_points import find_fixed_points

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
        ``"homoclinic"`` or ``"SNIC"`` from the period law (or ``"unknown"``).
    cycle_state : array, shape (4,)
        A point of the cycle at the upper end of the bracket.
    scaling : PeriodScaling or None
    """

    A: float
    bracket: tuple[float, float]
    kind: str
    cycle_state: NDArray[np.float64]
    scaling: PeriodScaling | None = None

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"A": self.A, "bracket": list(self.bracket), "kind": self.kind}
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
    """Everything :func:`bifurcation_diagram` found (see the module docstring)."""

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
        }


def bifurcation_diagram(
    R: float = 3.0, lam: float = 0.1, *, A_min: float = 1.2, A_max: float = 2.2,
    n_A: int = 41, variant: str = "relaxation", locate_transition: bool = True,
    scaling_points: int = 8,
) -> BifurcationDiagram:
    """Bifurcation diagram in ``A`` at fixed ``R``, ``lam`` (paper Fig. 3a).

    Parameters
    ----------
    R, lam : float
    A_min, A_max : float
        Range of ``A`` (``0 < A_min < A_max``).
    n_A : int
        Grid points for the regime rows (>= 2).
    variant : str
    locate_transition : bool
        Bisect for the lower end of the cycle and fit its period law.
    scaling_points : int
        Points of the period-law fit.
    """
    from granular_clock.errors import UserInputError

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
    sym_hopf = [p for p in points if p.kind == "hopf" and p.branch == "symmetric"]
    if sym_hopf and variant == "relaxation":
        a_h = max(p.A for p in sym_hopf)
        below = np.nonzero(A < a_h)[0][::-1]
        y = _start_below_hopf(sym_hopf[-1])
        last_with, last_state = None, None
        for i in below:
            c = measure_cycle(ModelParams(float(A[i]), R, lam, variant), y0=y,
                              t_transient=3000.0 if last_with is None else 1500.0)
            cycles[i] = c
            if c.periodic:
                y = c.final_state
                last_with, last_state = float(A[i]), c.final_state
            elif last_with is not None and last_state is not None:
                if locate_transition:
                    lower = locate_lower_transition(R, lam, last_with, float(A[i]), last_state,
                                                    variant=variant,
                                                    scaling_points=scaling_points)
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
    return BifurcationDiagram(R, lam, variant, A, points, branch, cycles, fixed, lower, regimes)
