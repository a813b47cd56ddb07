"""The package's model against the independent reference of model_reference.py.

Every place the model is written (the NumPy field and its analytic Jacobian in
model/equations.py, the compiled field in model/kernels.py, the symmetric state's
reduced matrix and the Hopf/pitchfork points built on it, Eggers's one-species
form) is compared with the model of docs/model.md written out again in
tests/model/model_reference.py, which never calls granular_clock.  These are the
fast tests that kill the model mutants of mutation/mutants/model.toml.
"""

import numpy as np
import pytest
from model_reference import (
    SYM,
    field,
    hopf_point,
    pitchfork_point,
    symmetric_eigenvalues,
)

from granular_clock.model import ModelParams, eggers_fixed_points, jacobian, rhs
from granular_clock.model.continuation import symmetric_bifurcations
from granular_clock.model.eggers import eggers_rhs, eggers_slope
from granular_clock.model.equations import symmetric_reduced_matrix
from granular_clock.model.kernels import field4

RNG = np.random.default_rng(151)
POINTS = [
    (RNG.uniform(-0.1, 1.1, 4), float(a), float(r), float(lam))
    for a, r, lam in zip(RNG.uniform(0.3, 4.0, 8), RNG.uniform(0.2, 6.0, 8),
                         RNG.uniform(0.02, 1.5, 8), strict=True)
]


@pytest.mark.parametrize(("y", "A", "R", "lam"), POINTS)
def test_numpy_field_is_the_reference_field(y, A, R, lam):
    # the same formula in another order of operations: equal to round-off (1e-15)
    np.testing.assert_allclose(rhs(y, ModelParams(A, R, lam)), field(y, A, R, lam),
                               rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize(("y", "A", "R", "lam"), POINTS)
def test_compiled_field_is_the_reference_field(y, A, R, lam):
    compiled = np.array(field4(*y, A, R, lam, 1.0))
    np.testing.assert_allclose(compiled, field(y, A, R, lam), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize(("y", "A", "R", "lam"), POINTS)
def test_analytic_jacobian_is_the_reference_fields_derivative(y, A, R, lam):
    # central differences of the reference: error O(h^2 f''') + 1e-16/h ~ 1e-10
    h = 1e-6
    numeric = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        numeric[:, j] = (field(y + e, A, R, lam) - field(y - e, A, R, lam)) / (2 * h)
    np.testing.assert_allclose(jacobian(y, ModelParams(A, R, lam)), numeric,
                               rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize(("A", "R"), [(1.2, 3.0), (1.67, 3.0), (1.9, 2.0), (2.5, 5.0)])
def test_reduced_matrix_has_the_reference_spectrum(A, R):
    """The 3x3 block plus the decoupled s_L + s_R mode (-lam) are the eigenvalues of
    the reference Jacobian at the symmetric state (finite differences: 1e-9)."""
    block = np.linalg.eigvals(symmetric_reduced_matrix(A, R, 0.1, 1.0))
    got = np.sort_complex(np.append(block, -0.1))
    np.testing.assert_allclose(got, np.sort_complex(symmetric_eigenvalues(A, R)), atol=1e-8)


@pytest.mark.parametrize("R", [2.5, 3.0, 3.5])
def test_hopf_and_pitchfork_points_are_the_reference_ones(R):
    points = symmetric_bifurcations(R, 0.1, 1.0, 3.0)
    hopf = [p for p in points if p.kind == "hopf"]
    pitchfork = [p for p in points if p.kind == "pitchfork"]
    A_h, omega_h = hopf_point(R)
    assert len(hopf) == 1 and hopf[0].A == pytest.approx(A_h, rel=1e-7)
    assert hopf[0].omega == pytest.approx(omega_h, rel=1e-7)
    assert any(p.A == pytest.approx(pitchfork_point(R), rel=1e-7) for p in pitchfork)
    np.testing.assert_array_equal(hopf[0].state, SYM)


@pytest.mark.parametrize("A", [0.3, 0.45, 0.8])
def test_eggers_fixed_points_solve_the_reference_equation(A):
    """Eggers's one-species model dn/dt = -n F(n) + (1-n) F(1-n), F(n) = exp(-n^2/A),
    written here: the package's field and slope are the reference's (the slope
    against central differences, h = 1e-6: error ~1e-10), every fixed point
    reported is a root (to 1e-10), and its stability is the sign of the slope.

    The field itself must be compared: F(n) = exp(-n/A) instead of exp(-n^2/A)
    multiplies dn/dt by the positive factor exp((n - n^2 - 1/4)/A) and leaves every
    fixed point, and the sign of every slope there, unchanged.
    """
    def f(n):
        return -n * np.exp(-n * n / A) + (1 - n) * np.exp(-(1 - n) ** 2 / A)

    grid = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(eggers_rhs(grid, A), f(grid), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(eggers_slope(grid, A), (f(grid + 1e-6) - f(grid - 1e-6)) / 2e-6,
                               rtol=1e-7, atol=1e-8)

    points = eggers_fixed_points(A)
    assert len(points) == (3 if A < 0.5 else 1)
    for n, _, stable in points:
        assert abs(f(n)) < 1e-10
        slope = (f(n + 1e-6) - f(n - 1e-6)) / 2e-6
        assert stable == (slope < 0)
