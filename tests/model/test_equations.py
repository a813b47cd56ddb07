"""The vector field, its Jacobian, the variants, the Eggers limit and parameter checks."""

import numpy as np
import pytest

from granular_clock.errors import UserInputError
from granular_clock.model import (
    EGGERS_PITCHFORK_A,
    SYMMETRIC_STATE,
    ModelParams,
    eggers_fixed_points,
    jacobian,
    rhs,
    symmetric_fixed_point,
)
from granular_clock.model.equations import rhs_array, symmetric_reduced_matrix
from granular_clock.model.kernels import field4

RNG = np.random.default_rng(20240601)
RANDOM_PARAMS = [
    ModelParams(A=float(a), R=float(r), lam=float(l), variant=v)
    for a, r, l, v in zip(
        RNG.uniform(0.2, 5.0, 12),
        RNG.uniform(0.0, 6.0, 12),
        RNG.uniform(0.01, 2.0, 12),
        ["relaxation", "printed"] * 6,
        strict=True,
    )
]


@pytest.mark.parametrize("params", RANDOM_PARAMS, ids=str)
def test_symmetric_state_is_fixed_point_for_any_parameters(params):
    # Exact by symmetry: the two flux terms are identical floats at n = m = 1/2.
    assert np.all(rhs(SYMMETRIC_STATE, params) == 0.0)


@pytest.mark.parametrize("params", RANDOM_PARAMS, ids=str)
def test_analytic_jacobian_matches_central_finite_differences(params):
    y = RNG.uniform(-0.2, 1.2, size=4)
    h = 1e-6
    numeric = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        numeric[:, j] = (rhs(y + e, params) - rhs(y - e, params)) / (2 * h)
    # Central differences err by O(h^2 f''') ~ 1e-12 plus round-off ~ 1e-16/h = 1e-10.
    np.testing.assert_allclose(jacobian(y, params), numeric, rtol=1e-7, atol=1e-8)


def test_vectorised_field_and_jacobian_match_pointwise_values():
    ys = RNG.uniform(0, 1, size=(5, 4))
    p = RANDOM_PARAMS[0]
    batch = rhs(ys, p)
    J = jacobian(ys, p)
    for k in range(5):
        np.testing.assert_array_equal(batch[k], rhs(ys[k], p))
        np.testing.assert_array_equal(J[k], jacobian(ys[k], p))


def test_compiled_kernel_field_equals_numpy_field():
    for p in RANDOM_PARAMS[:4]:
        y = RNG.uniform(0, 1, size=4)
        compiled = field4(*y, p.A, p.R, p.lam, p.relaxation_sign)
        np.testing.assert_allclose(compiled, rhs(y, p), rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("params", RANDOM_PARAMS[:6], ids=str)
def test_symmetric_3x3_block_and_decoupled_mode_give_full_spectrum(params):
    full = np.sort_complex(symmetric_fixed_point(params).eigenvalues)
    block = np.linalg.eigvals(
        symmetric_reduced_matrix(params.A, params.R, params.lam, params.relaxation_sign)
    )
    expected = np.sort_complex(np.append(block, -params.relaxation_sign * params.lam))
    np.testing.assert_allclose(full, expected, atol=1e-12)


def test_printed_sign_makes_symmetric_state_unstable_for_every_A():
    for A in (0.5, 1.67, 3.0, 10.0):
        fp = symmetric_fixed_point(ModelParams(A, variant="printed"))
        assert fp.eigenvalues.real.max() >= 0.1 - 1e-12  # the s_L + s_R mode grows at +lam


def test_relaxation_sign_is_the_default_variant():
    assert ModelParams(1.0).variant == "relaxation"
    assert np.all(rhs(np.array([0.5, 0.5, 0.0, 0.0]), ModelParams(1.0))[2:] > 0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"A": 0.0}, "A"),
        ({"A": -1.0}, "A"),
        ({"A": float("nan")}, "A"),
        ({"A": 1.0, "lam": 0.0}, "lam"),
        ({"A": 1.0, "R": -0.1}, "R"),
        ({"A": 1.0, "variant": "paper"}, "variant"),
    ],
)
def test_bad_parameters_are_rejected_with_the_parameter_named(kwargs, name):
    with pytest.raises(UserInputError, match=name):
        ModelParams(**kwargs)


def test_eggers_symmetric_state_loses_stability_in_a_pitchfork_at_half():
    above = eggers_fixed_points(EGGERS_PITCHFORK_A * 1.02)
    below = eggers_fixed_points(EGGERS_PITCHFORK_A * 0.98)
    assert [p[0] for p in above] == [0.5] and above[0][2]
    assert len(below) == 3 and not below[1][2] and below[0][2] and below[2][2]
    # Pitchfork: the branches are mirror images, n* + n** = 1.
    assert below[0][0] + below[2][0] == pytest.approx(1.0, abs=1e-12)


def test_rhs_array_broadcasts_parameter_grids():
    A = np.linspace(1, 2, 3)[:, None]
    R = np.linspace(0, 4, 5)[None, :]
    y = np.broadcast_to(np.array([0.3, 0.6, 0.1, 0.2]), (3, 5, 4))
    out = rhs_array(y, A, R, 0.1)
    assert out.shape == (3, 5, 4)
    np.testing.assert_allclose(out[1, 2], rhs(y[1, 2], ModelParams(A[1, 0], R[0, 2])))
