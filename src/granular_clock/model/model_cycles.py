"""The model's limit cycles by continuation in ``A`` (issue 13), and what ends them.

Branches of cycles of the four-variable model ([`.cycle_branch`][granular_clock.model.cycle_branch],
collocation in [`.collocation`][granular_clock.model.collocation]) started from the symmetric
state's Hopf point, from the asymmetric pair's Hopf point, or from a cycle found by integration.
[`lower_end`][granular_clock.model.model_cycles.lower_end] reads off the branch where the stable
cycle followed down from the symmetric Hopf point ends and why (the ``kind`` of the lower transition
in ``model bifurcation``):

- ``"fold"``: a fold of cycles (LPC) where the stable cycle meets an unstable one;
- ``"homoclinic"``: the period grows without bound before any loss of stability;
- ``"period-doubling"``, ``"torus"``: a multiplier leaves through -1 / as a complex pair;
- ``"hopf"``: the cycle shrinks back into a Hopf point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from granular_clock.errors import UserInputError
from granular_clock.model.collocation import Problem
from granular_clock.model.cycle_branch import (
    CycleBranch,
    continue_cycles,
    start_from_hopf,
    start_from_integration,
)
from granular_clock.model.equations import ModelParams, jacobian_array, rhs_array
from granular_clock.model.fixed_points import find_fixed_points

#: Default continuation settings for the model (arclength steps, see continue_cycles).
MODEL_STEP = 0.01
MODEL_MAX_STEP = 0.05


def model_problem(R: float, lam: float, variant: str = "relaxation") -> Problem:
    """The model's field as a ``Problem`` in the parameter ``A``."""
    sign = ModelParams(1.0, R, lam, variant).relaxation_sign
    return Problem(lambda x, A: rhs_array(x, A, R, lam, sign),
                   lambda x, A: jacobian_array(x, A, R, lam, sign), 4, "A")


def branch_from_hopf(
    R: float, lam: float, A_hopf: float, state: NDArray[np.float64], *, A_min: float,
    A_max: float, variant: str = "relaxation", n_intervals: int = 40,
    period_max: float = np.inf, max_steps: int = 300,
) -> CycleBranch:
    """Continue the cycles born at the Hopf point ``(state, A_hopf)`` within ``[A_min, A_max]``."""
    problem = model_problem(R, lam, variant)
    orbit, tangent = start_from_hopf(problem, state, A_hopf, n_intervals=n_intervals)
    return continue_cycles(problem, orbit, tangent, p_min=A_min, p_max=A_max, step=MODEL_STEP,
                           max_step=MODEL_MAX_STEP, period_max=period_max, max_steps=max_steps)


def branch_from_integration(
    R: float, lam: float, A: float, *, A_min: float, A_max: float, direction: float = -1.0,
    y0: NDArray[np.float64] | None = None, variant: str = "relaxation", n_intervals: int = 80,
    period_max: float = np.inf, max_steps: int = 300,
) -> CycleBranch:
    """Continue the cycle that integration from ``y0`` (default the Fig. 1a start) reaches at ``A``.

    Raises
    ------
    UserInputError
        If the integration ends on a fixed point (no cycle to start from).
    """
    from granular_clock.model.cycles import measure_cycle

    params = ModelParams(A, R, lam, variant)
    if not A_min <= A <= A_max:
        raise UserInputError(f"start A must lie in [A_min, A_max] = [{A_min!r}, {A_max!r}], "
                             f"got {A!r}")
    c = measure_cycle(params, y0=y0)
    if not c.periodic:
        raise UserInputError(f"no cycle at A={A!r} (R={R!r}, lam={lam!r}): integration from the "
                             f"start settles on a fixed point (mean n = {c.mean_n:.4f})")
    problem = model_problem(R, lam, variant)
    orbit, tangent = start_from_integration(problem, c.final_state, A, n_intervals=n_intervals,
                                            period_guess=c.period, direction=direction)
    return continue_cycles(problem, orbit, tangent, p_min=A_min, p_max=A_max, step=MODEL_STEP,
                           max_step=MODEL_MAX_STEP, period_max=period_max, max_steps=max_steps)


@dataclass(frozen=True)
class BranchEnd:
    """Where the stable part of a branch (from its start) ends and why.

    Attributes
    ----------
    kind : str
        See the module docstring.
    A : float
    period : float
    multipliers : complex array, shape (4,)
    index : int
        Position in the branch's points of the last stable cycle.
    """

    kind: str
    A: float
    period: float
    multipliers: NDArray[np.complex128]
    index: int

    def to_dict(self) -> dict[str, object]:
        return {"kind": self.kind, "A": self.A, "period": self.period,
                "multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers]}


def lower_end(branch: CycleBranch) -> BranchEnd | None:
    """Where the stable cycles at the start of ``branch`` stop being stable cycles.

    Returns ``None`` if the branch starts unstable, or stays stable to the end of
    its parameter range.
    """
    if not branch.points or not branch.points[0].stable:
        return None
    names = {"LPC": "fold", "PD": "period-doubling", "NS": "torus"}
    last_stable = 0
    for i, c in enumerate(branch.points):
        if not c.stable:
            break
        last_stable = i
    for sp in branch.special:
        if sp.index >= last_stable and sp.index <= last_stable + 1:
            return BranchEnd(names[sp.kind], sp.point.p, sp.point.T, sp.point.multipliers,
                             last_stable)
    if last_stable == len(branch.points) - 1 and branch.end in ("homoclinic", "hopf"):
        c = branch.points[-1]
        fit = branch.homoclinic
        p = fit["p_star"] if fit and fit.get("resolved", True) else c.p
        return BranchEnd(branch.end, p, c.T, c.multipliers, last_stable)
    return None


def nearest_fixed_point(branch: CycleBranch, R: float, lam: float, variant: str = "relaxation"
                        ) -> dict[str, object]:
    """The fixed point that the last cycle of ``branch`` passes closest to.

    Near a homoclinic orbit this is the saddle the orbit is homoclinic to; its
    unstable eigenvalue is the rate of the period law ``T ~ (1/lambda_u) ln(1/delta)``.
    """
    c = branch.points[-1]
    x = c.orbit.evaluate(np.linspace(0.0, 1.0, 20 * c.orbit.X.shape[0], endpoint=False))
    best = None
    for fp in find_fixed_points(ModelParams(c.p, R, lam, variant)):
        d = float(np.linalg.norm(x - fp.state, axis=1).min())
        if best is None or d < best[0]:
            best = (d, fp)
    assert best is not None
    d, fp = best
    return {"kind": fp.kind, "state": fp.state.tolist(), "distance": d,
            "unstable_eigenvalue": float(fp.eigenvalues[0].real), "A": c.p}


def closest_approach(branch: CycleBranch, state: NDArray[np.float64], *, samples: int = 40000
                     ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closest distance ``delta`` of each cycle of ``branch`` to ``state``, and its passages.

    A cycle near an orbit homoclinic to the saddle ``state`` passes it in a time
    ``(1/lambda_u + 1/lambda_s) ln(1/delta) + O(1)`` per passage (linear flow near
    the saddle: entering at ``epsilon`` from its stable manifold, the orbit is
    closest at ``delta ~ epsilon^(lambda_s/(lambda_s + lambda_u))`` and leaves after
    ``ln(1/epsilon)/lambda_u``; ``lambda_s`` the leading stable rate), so ``T``
    against ``ln(1/delta)`` has slope ``k (1/lambda_u + 1/lambda_s)`` for ``k``
    passages per period.

    Returns
    -------
    delta : array, shape (n,)
    passages : int array, shape (n,)
        Local minima of the distance below ``1.5 delta`` in one period (each cycle
        sampled at ``samples`` equally spaced ``tau``).
    """
    state = np.asarray(state, dtype=float)
    delta = np.empty(len(branch.points))
    passages = np.empty(len(branch.points), dtype=np.int64)
    tau = np.linspace(0.0, 1.0, samples, endpoint=False)
    for i, c in enumerate(branch.points):
        d = np.linalg.norm(c.orbit.evaluate(tau) - state, axis=1)
        delta[i] = d.min()
        low = (d < np.roll(d, 1)) & (d <= np.roll(d, -1)) & (d < 1.5 * delta[i])
        passages[i] = int(low.sum())
    return delta, passages
