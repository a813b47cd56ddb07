"""simulate_model: shapes, the deterministic integrator, and the noisy one at D = 0."""

import numpy as np
import pytest

from granular_clock.errors import UserInputError
from granular_clock.model import ModelParams, simulate_model, simulate_noisy


def test_simulate_model_returns_time_grid_and_states():
    run = simulate_model(ModelParams(1.67), 100.0, dt_sample=0.5)
    assert run.t.shape == (201,) and run.y.shape == (201, 4)
    np.testing.assert_allclose(run.y[0], [1, 0, 0, 0])
    several = simulate_model(ModelParams(1.67), 10.0, D=1e-4, seed=3, n_realisations=3)
    assert several.y.shape == (3, 21, 4)


def test_noisy_integrator_with_zero_noise_reproduces_adaptive_deterministic_run():
    params = ModelParams(1.67)
    exact = simulate_model(params, 300.0, dt_sample=1.0)
    heun = simulate_noisy(params, 300.0, D=0.0, dt=0.01, dt_sample=1.0)
    # Heun is second order: global error ~ C dt^2 with C ~ 1e-2 here over 300 time
    # units (measured 4e-6 at t = 200); 1e-4 leaves margin but catches an O(dt) bug.
    np.testing.assert_allclose(heun.y, exact.y, atol=1e-4)


def test_noise_is_reproducible_with_a_seed_and_differs_between_realisations():
    params = ModelParams(1.67)
    a = simulate_model(params, 50.0, D=1e-3, seed=7, n_realisations=2)
    b = simulate_model(params, 50.0, D=1e-3, seed=7, n_realisations=2)
    np.testing.assert_array_equal(a.y, b.y)
    assert np.abs(a.y[0, -1] - a.y[1, -1]).max() > 1e-4


def test_noise_variance_of_a_free_component_grows_like_2Dt():
    # s_L + s_R relaxes at rate lam; with lam tiny each s performs a free Wiener
    # walk over short times: Var(s_L(t)) ~ 2 D t.
    params = ModelParams(1.67, lam=1e-6)
    D, t = 1e-4, 20.0
    run = simulate_model(params, t, D=D, seed=11, n_realisations=2000, dt_sample=t,
                         y0=(0.5, 0.5, 0.25, 0.25))
    var = run.y[:, -1, 2].var()
    # 2000 samples: relative standard error of a variance sqrt(2/2000) = 3 %.
    assert var == pytest.approx(2 * D * t, rel=0.12)


@pytest.mark.parametrize(
    "kwargs",
    [{"D": -1e-3}, {"n_realisations": 0}, {"dt_sample": 0.0}, {"t_end": -1.0}],
)
def test_bad_run_arguments_raise_user_input_error(kwargs):
    args = {"t_end": 10.0, **kwargs}
    t_end = args.pop("t_end")
    with pytest.raises(UserInputError):
        simulate_model(ModelParams(1.67), t_end, **args)
