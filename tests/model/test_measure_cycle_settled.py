"""``measure_cycle`` on a trajectory that settles onto the symmetric state: once
``n`` sits at 1/2 to rounding, the section event ``n - 1/2`` changes sign from
noise, and scipy's root finder, handed a step whose dense output does not
bracket the root, raised ``ValueError`` (the fitted model of a 20,000-unit run
at ``gamma = 0.58``: ``fluxes --compare`` reported it as "failed: f(a) and
f(b) must have different signs").  Seen failing before the fix; now the
attractor is measured: the homogeneous fixed point."""

from __future__ import annotations

from granular_clock.model.cycles import measure_cycle
from granular_clock.model.equations import ModelParams


def test_a_trajectory_settling_on_the_symmetric_state_is_measured():
    params = ModelParams(A=3.7006974327145925, R=5.3088938732238375, lam=0.23643963855732733)
    cycle = measure_cycle(params, t_transient=3000.0, t_max=40000.0)
    assert not cycle.periodic
    assert abs(cycle.mean_n - 0.5) < 1e-6 and abs(cycle.mean_m - 0.5) < 1e-6
