"""The empirical four-variable model of the granular clock (paper, section 3).

Public API (see docs/model.md)::

    from granular_clock.model import ModelParams, simulate_model

    params = ModelParams(A=1.67, R=3.0, lam=0.1)        # relaxation sign (default)
    run = simulate_model(params, 2000.0, dt_sample=0.5)  # run.t (n,), run.y (n, 4)
    noisy = simulate_model(params, 2000.0, D=1e-4, seed=1, n_realisations=8)

``variant="printed"`` selects the sign printed in the paper.
"""

from granular_clock.model.continuation import (
    BifurcationPoint,
    Branch,
    asymmetric_bifurcations,
    continue_asymmetric,
    hopf_line,
    symmetric_bifurcations,
)
from granular_clock.model.cycles import CycleMeasurement, measure_cycle
from granular_clock.model.eggers import EGGERS_PITCHFORK_A, eggers_fixed_points, eggers_rhs
from granular_clock.model.equations import (
    SYMMETRIC_STATE,
    VARIANTS,
    ModelParams,
    jacobian,
    rhs,
)
from granular_clock.model.fixed_points import (
    FixedPoint,
    find_fixed_points,
    symmetric_fixed_point,
)
from granular_clock.model.integrate import DEFAULT_Y0, ModelRun, simulate_model
from granular_clock.model.noise import simulate_noisy

__all__ = [
    "DEFAULT_Y0",
    "EGGERS_PITCHFORK_A",
    "SYMMETRIC_STATE",
    "VARIANTS",
    "BifurcationPoint",
    "Branch",
    "CycleMeasurement",
    "FixedPoint",
    "ModelParams",
    "ModelRun",
    "asymmetric_bifurcations",
    "continue_asymmetric",
    "eggers_fixed_points",
    "eggers_rhs",
    "find_fixed_points",
    "hopf_line",
    "jacobian",
    "measure_cycle",
    "rhs",
    "simulate_model",
    "simulate_noisy",
    "symmetric_bifurcations",
    "symmetric_fixed_point",
]
