"""Model runs of known regime are classified correctly (lam = 0.1, R = 3).

A = 1.67 is the paper's periodic example; A = 3 (far above the Hopf point) relaxes
to the symmetric state; A = 1 (far below the lower transition A_c = 1.61 of
docs/model.md) to an asymmetric fixed point (offsets ~0.5 and ~0.45 of n and m: a
regression value, the package's own model run, not an independent one).  The
symmetric state's stability above the Hopf point, and the Hopf point, are checked independently
in tests/model/test_cli_success.py.  Deterministic runs, n_left = y[:, :2].
"""

import pytest

from granular_clock.analysis import classify
from granular_clock.model import ModelParams, simulate_model


@pytest.mark.parametrize(
    ("A", "regime"), [(1.67, "periodic"), (3.0, "homogeneous"), (1.0, "asymmetric")]
)
def test_model_regime_is_recognised(A, regime):
    run = simulate_model(ModelParams(A, R=3.0, lam=0.1), 2000.0, dt_sample=0.5)
    assert classify(run.t, run.y[:, :2]) == regime
