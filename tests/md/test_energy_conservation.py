"""Elastic discs with elastic walls conserve energy to round-off, and no two discs
ever overlap.

Bound on round-off: every event changes one or two discs' energies by a few ulp
of their own energy (relative 1e-16 each); even if all of them added up with
the same sign, ``n_events * 1e-16 / N`` of the total energy after the ~4e6 events
of a 1e6-collision run of 290 discs is ~1e-12.  The tolerance 1e-10 leaves a
factor 100 on that worst case, while a wrong wall reflection or a disc advanced
with a wrong time changes the energy by ~1/N = 2e-3 of the total.

At ``alpha = 1`` energy cannot see a disc--disc collision that goes wrong: a pair
that is never checked flies through itself, a collision along a wrong normal or
at a late contact time reflects velocities elastically all the same.  What they
leave is overlapping discs.  So the runs stop at many collision instants (a
budget of collisions stops the loop right after one) and a brute-force pair
check (``geometry_violations``, a sort-and-sweep over all pairs) asserts, at each
stop, that no pair overlaps by more than round-off (1e-9: contact times are
exact to ~1e-13 on these scales) and that some pair is in contact (the colliding
one: the overlap is 0 to round-off, so the check looks at a contact instant).
In this dense gas (area fraction 0.26, ~2 collisions per disc per time unit) a
pair in 256 flying through each other leaves some pair overlapping at about
every other instant, a contact late by a relative 1e-5 leaves the colliding
pair overlapping by ~1e-6 at every stop.
"""

from __future__ import annotations

import numpy as np

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

TOL = 1e-10


def relative_energy_drift(sim: Simulation, n_collisions: int, chunks: int, key: str) -> float:
    """Worst relative change of energy ``key`` over ``chunks`` stops, each right
    after a collision, asserting at each stop that discs are in contact, never
    overlapping, and inside the box."""
    start = sim.energy()[key]
    worst = 0.0
    for k in range(1, chunks + 1):
        stopped_by_budget = sim.advance(1e12, max_collisions=k * n_collisions // chunks)
        assert stopped_by_budget
        worst = max(worst, abs(sim.energy()[key] - start) / start)
        violations = sim.geometry_violations()
        assert abs(violations["overlap"]) < 1e-9, (sim.collisions, violations)
        assert max(violations["outside"], violations["partition"]) < 1e-9, violations
    assert sim.collisions == n_collisions
    return worst


def test_elastic_gas_in_gravity_conserves_kinetic_plus_potential_energy():
    # a dense bidisperse gas (area fraction 0.26, few cell crossings per
    # collision), elastic floor: a closed Hamiltonian system
    config = SimulationConfig(
        species=(Species("small", 280, 1.0), Species("big", 10, 3.0, 2.0)), W=30.0, H=30.0,
        gamma=0.5, alpha=1.0, floor="elastic", initial="random", seed=2,
    )
    sim = Simulation(config)
    drift = relative_energy_drift(sim, 1_000_000, chunks=400, key="total")
    assert drift < TOL
    assert sim.event_counts["floor"] > 10_000  # the floor, walls and tip took part
    assert sim.event_counts["partition"] + sim.event_counts["corner"] > 100
    violations = sim.geometry_violations()
    assert max(violations.values()) < 1e-9, violations


def test_elastic_gas_without_gravity_conserves_kinetic_energy():
    config = SimulationConfig(
        species=(Species("small", 280, 1.0), Species("big", 10, 3.0, 2.0)), W=30.0, H=30.0,
        g=0.0, alpha=1.0, floor="elastic", initial="random", seed=3,
        initial_velocity_temperature=1.0,
    )
    sim = Simulation(config)
    drift = relative_energy_drift(sim, 200_000, chunks=200, key="kinetic")
    assert drift < TOL
    # without gravity the discs fill the box: both sides, partition and tip are hit
    assert sim.event_counts["corner"] > 0
    assert 0 < sim.observe()["n_left"][0] < 1
    assert np.isfinite(sim.time) and sim.time > 0
