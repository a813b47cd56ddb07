"""The box's fixed boundaries stay elastic and specular whatever ``alpha`` is.

Only disc--disc collisions lose energy (restitution ``alpha``); the side walls,
the ceiling, the partition's faces and its tip, and an elastic floor reflect the
normal velocity unchanged.  Every run here is at ``alpha = 0.5``, where a
boundary that wrongly used ``alpha`` would take 3/4 of the normal kinetic energy
at each contact.  Single discs (nothing to collide with: ``pair == 0`` is
asserted) so that kinetic plus potential energy is conserved exactly up to
round-off and the minimum-speed backstop (at most ``m g delta`` per tip or
elastic-floor contact, ``delta = 1e-9 sigma1`` as documented in
``md/engine.py``), which is also checked here for a disc resting on the floor
and on the tip.

The partition is a wall only below its top: a disc flying over it passes, one
below its top bounces off whichever face it meets, from either side.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import set_discs

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

ALPHA = 0.5
#: the backstop's documented gap, in sigma1 (not read from the code under test)
DELTA = 1e-9


def single_disc(diameter: float, W: float, H: float, wall_h: float, g: float) -> Simulation:
    config = SimulationConfig(
        species=(Species("disc", 1, diameter),), W=W, H=H, partition_height=wall_h, g=g,
        gamma=0.5, alpha=ALPHA, floor="elastic", duration=1.0,
    )
    return Simulation(config)


# g = 0, W = H = 20, partition of height 10, discs of radius 1 moving at speed 2
# along an axis: (start, velocity, the event kind, the centre's coordinate at the
# contact along the motion)
FLIGHTS = {
    # (the faces first: a copy that lost a face's test moves a disc back in time at
    # every prediction and hangs; with pytest -x these fail first, by an assertion)
    "left face (from box L)": ((5.0, 3.0), (2.0, 0.0), "partition", 9.0),
    "right face (from box R)": ((15.0, 3.0), (-2.0, 0.0), "partition", 11.0),
    "left face, centre just below the top": ((5.0, 10.0 - 1e-6), (2.0, 0.0), "partition", 9.0),
    "right face, centre just below the top": ((15.0, 10.0 - 1e-6), (-2.0, 0.0), "partition",
                                              11.0),
    "left wall": ((5.0, 3.0), (-2.0, 0.0), "wall", 1.0),
    "right wall": ((15.0, 3.0), (2.0, 0.0), "wall", 19.0),
    "ceiling": ((5.0, 15.0), (0.0, 2.0), "wall", 19.0),
    "elastic floor": ((15.0, 5.0), (0.0, -2.0), "floor", 1.0),
}


@pytest.mark.parametrize("name", list(FLIGHTS))
def test_a_disc_flying_into_a_boundary_reverses_its_normal_velocity_exactly(name):
    """Straight flights (``g = 0``) into each kind of boundary: one contact of the
    right kind at ``|distance| / speed``, then the exact reversed flight (position
    and velocity to 1e-12, a few round-offs: every quantity is a sum of a few O(10)
    terms).  Below the partition's top both faces are walls, from either side."""
    (x0, y0), (vx, vy), kind, contact = FLIGHTS[name]
    sim = single_disc(2.0, 20.0, 20.0, 10.0, 0.0)
    set_discs(sim, [x0], [y0], [vx], [vy])
    along = 0 if vx != 0 else 1
    start = (x0, y0)[along]
    v = (vx, vy)[along]
    t_contact = (contact - start) / v
    later = 1.5  # then 3 units back from the contact: no other boundary within reach
    sim.advance(t_contact + later)
    counts = sim.event_counts
    assert counts[kind] == 1
    others = {"floor", "wall", "partition", "corner", "pair"} - {kind}
    assert all(counts[o] == 0 for o in others), counts
    snap = sim.snapshot()
    expected = [x0, y0, -vx, -vy]
    expected[along] = contact - v * later
    assert [snap[c][0] for c in ("x", "y", "vx", "vy")] == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("clearance", [1e-6, 0.3, 4.0])
def test_a_disc_flying_over_the_partition_passes_to_the_other_box(clearance):
    """A disc whose lowest point flies ``clearance`` above the partition's top meets
    neither face nor tip: it crosses from box L to box R untouched (position to
    1e-12, no event of any boundary kind before the far wall)."""
    r = 1.0
    y = 10.0 + r + clearance
    sim = single_disc(2.0, 20.0, 20.0, 10.0, 0.0)
    set_discs(sim, [5.0], [y], [2.0], [0.0])
    sim.advance(6.5)  # x = 18 < W - r: the right wall is still ahead
    counts = sim.event_counts
    assert counts["partition"] == counts["corner"] == counts["wall"] == 0
    snap = sim.snapshot()
    assert (snap["x"][0], snap["y"][0]) == pytest.approx((18.0, y), abs=1e-12)
    # and back the other way
    set_discs(sim, [15.0], [y], [-2.0], [0.0])
    sim.advance(6.5)
    assert sim.event_counts["partition"] == sim.event_counts["corner"] == 0
    assert sim.snapshot()["x"][0] == pytest.approx(2.0, abs=1e-12)


def test_a_disc_thrown_over_the_partition_under_gravity_lands_in_the_other_box():
    """Under gravity: thrown from box L on a parabola whose centre stays more than
    ``r`` above the tip while within ``r`` of the partition's line, the disc lands
    in box R where the free parabola says (to 1e-9), having met no face or tip."""
    g, r = 1.0, 1.0
    sim = single_disc(2.0, 20.0, 20.0, 10.0, g)
    x0, y0, vx, vy = 5.0, 12.0, 1.0, 3.0
    # within r of the partition's line (t in [4, 6]) the centre is at y >= 12, 2 above
    # the tip; it lands at t = 3 + sqrt(31) = 8.57, x = 13.57, before the right wall
    set_discs(sim, [x0], [y0], [vx], [vy])
    t_land = (vy + math.sqrt(vy * vy + 2 * g * (y0 - r))) / g
    sim.advance(t_land - 0.1)
    counts = sim.event_counts
    assert counts["partition"] == counts["corner"] == counts["wall"] == counts["floor"] == 0
    snap = sim.snapshot()
    t = t_land - 0.1
    assert (snap["x"][0], snap["y"][0]) == pytest.approx(
        (x0 + vx * t, y0 + vy * t - 0.5 * g * t * t), abs=1e-9)
    assert snap["x"][0] > 10.0 + r


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_lone_disc_keeps_its_energy_over_hundreds_of_boundary_contacts(seed):
    """A disc of diameter 3 in a 16 x 16 box with a partition of height 8, started
    at random above the partition with energy enough to reach the ceiling, bounces
    chaotically off every boundary for 3000 time units (hundreds of contacts of
    each kind, asserted).  Energy is conserved to round-off (observed ~3e-15
    relative; bound 1e-12, plus the backstop's ``m g delta`` per tip or floor
    contact, which a slide over the tip may cost).  A dissipative boundary loses
    a quarter to three quarters of the disc's energy in its first few contacts."""
    rng = np.random.default_rng(seed)
    sim = single_disc(3.0, 16.0, 16.0, 8.0, 1.0)
    r = 1.5
    side = rng.integers(2)
    x = rng.uniform(r, 8.0 - r) + 8.0 * side
    y = rng.uniform(11.0, 14.0)
    # kinetic energy of 4 to 6 (m = 1): E = g y + K > g (H - r) = 14.5, the ceiling
    speed = math.sqrt(2 * rng.uniform(4.0, 6.0))
    angle = rng.uniform(0, 2 * math.pi)
    set_discs(sim, [x], [y], [speed * math.cos(angle)], [speed * math.sin(angle)])
    e0 = sim.energy()["total"]
    assert e0 > 14.5
    sim.advance(3000.0)
    counts = sim.event_counts
    assert counts["pair"] == 0
    # floor, walls (sides and ceiling), faces, tip: each many times
    assert counts["floor"] > 200 and counts["wall"] > 200
    assert counts["partition"] > 100 and counts["corner"] > 50
    contacts = counts["floor"] + counts["corner"]
    assert abs(sim.energy()["total"] - e0) <= 1e-12 * e0 + 1.0 * 1.0 * DELTA * contacts
    assert max(sim.geometry_violations().values()) < 1e-9


def test_a_disc_between_floor_and_ceiling_keeps_its_period():
    """A disc thrown straight up from the floor at ``v0`` with ``v0^2 > 2 g L``
    (``L = H - 2r``, the centre's free height) meets the ceiling after
    ``t_up = (v0 - sqrt(v0^2 - 2 g L)) / g``, comes back to the floor after as
    long, and repeats: contacts at every ``t_up``, ceiling and floor in turn, and
    at ``2 K t_up + t_up / 2`` it is where a first flight puts it at ``t_up / 2``.
    Every event is a closed-form root, so 1e-9 allows a million round-offs on
    O(1)-O(10) values; a ceiling or floor with restitution 0.5 would leave the
    disc far below after the first contact."""
    W, H, d, g = 20.0, 20.0, 2.0, 1.0
    r = d / 2
    length = H - d
    v0 = 1.2 * math.sqrt(2 * g * length)
    t_up = (v0 - math.sqrt(v0 * v0 - 2 * g * length)) / g
    sim = single_disc(d, W, H, 10.0, g)
    set_discs(sim, [W / 4], [r], [0.0], [v0])
    k = 200
    sim.advance((2 * k + 0.5) * t_up)
    counts = sim.event_counts
    assert counts["wall"] == k  # ceiling only (v_x = 0)
    assert counts["floor"] == k
    assert counts["pair"] == counts["partition"] == counts["corner"] == 0
    snap = sim.snapshot()
    t = 0.5 * t_up
    assert (snap["x"][0], snap["y"][0], snap["vx"][0], snap["vy"][0]) == pytest.approx(
        (W / 4, r + v0 * t - 0.5 * g * t * t, 0.0, v0 - g * t), abs=1e-9
    )


@pytest.mark.parametrize("where", ["floor", "tip"])
def test_the_backstop_gives_a_resting_disc_at_most_m_g_delta(where):
    """A disc at rest on the elastic floor (or on the partition's tip, straight
    above it) would bounce infinitely often; the backstop makes it leave each
    contact with ``v_min = sqrt(2 g delta)``, so it hops ``delta`` high every
    ``2 v_min / g`` and its energy stays within ``m g delta`` of rest (checked at
    200 times to a relative 1e-5 of ``m g delta``: the round-off of ``m g y`` at
    ``y = 11`` is ~2e-15, a 500,000th of it).
    The number of contacts in a time ``T`` is ``T g / (2 v_min)`` (to +-1): the
    bound holds per contact, not by a lucky rarity of contacts."""
    W, H, wall_h, g, mass = 20.0, 20.0, 10.0, 1.0, 1.0
    r = 1.0
    sim = single_disc(2.0, W, H, wall_h, g)
    x, y = (W / 4, r) if where == "floor" else (W / 2, wall_h + r)
    set_discs(sim, [x], [y], [0.0], [0.0])
    e_rest = mass * g * y
    v_min = math.sqrt(2 * g * DELTA)
    period = 2 * v_min / g
    t_end = 0.05
    excess = []
    for t in np.linspace(t_end / 200, t_end, 200):
        sim.advance(float(t))
        excess.append(sim.energy()["total"] - e_rest)
    excess = np.array(excess)
    assert excess.max() <= mass * g * DELTA * (1 + 1e-5), excess.max()
    assert excess.min() >= -1e-14
    kind = "floor" if where == "floor" else "corner"
    contacts = sim.event_counts[kind]
    assert abs(contacts - t_end / period) <= 1.5, (contacts, t_end / period)
    snap = sim.snapshot()
    assert snap["x"][0] == x  # a vertical hop, never sideways
    assert y <= snap["y"][0] <= y + DELTA * (1 + 1e-5)
