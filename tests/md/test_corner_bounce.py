"""A disc meeting the partition's top end point bounces as a disc/point contact.

One disc of radius ``r``, elastic floor, nothing else in its way: the contact
time and point follow from the free flight in closed form, and the bounce is a
specular reflection of the velocity about the unit normal from the corner to the
centre.  The engine brackets and bisects the quartic to round-off, so the
tolerance is 1e-9 on O(1)-O(10) quantities: a million times round-off, but far
below any modelling error (treating the corner as a flat wall, or the disc as a
point, is wrong by O(b) = O(0.1-1)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import set_discs

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

TOL = 1e-9
R = 1.0
W = H = 20.0
WALL_H = 10.0


ALPHAS = [1.0, 0.5]


def single_disc(g: float, alpha: float) -> Simulation:
    config = SimulationConfig(
        species=(Species("disc", 1, 2 * R),), W=W, H=H, g=g, gamma=0.5, alpha=alpha,
        floor="elastic", duration=10.0,
    )
    return Simulation(config)


def reflect(vx: float, vy: float, nx: float, ny: float) -> tuple[float, float]:
    vn = vx * nx + vy * ny
    return vx - 2 * vn * nx, vy - 2 * vn * ny


def assert_bounce(sim: Simulation, t_contact: float, contact, velocity_after) -> None:
    """Run across the contact and compare the disc's stored state with theory.

    After an event the engine stores the disc's position and velocity at the event
    time ``t_local``; no cell crossing lies within 1e-6 of the contacts below, so
    the stored state is the corner contact's.
    """
    sim.advance(t_contact - 1e-6)
    assert sim.event_counts["corner"] == 0
    cells_before = sim.event_counts["cell"]
    sim.advance(t_contact + 1e-6)
    assert sim.event_counts["corner"] == 1
    assert sim.event_counts["cell"] == cells_before
    s = {name: sim.disc(name) for name in ("t_local", "x", "y", "vx", "vy")}
    assert s["t_local"][0] == pytest.approx(t_contact, abs=TOL)
    assert (s["x"][0], s["y"][0]) == pytest.approx(contact, abs=TOL)
    assert (s["vx"][0], s["vy"][0]) == pytest.approx(velocity_after, abs=TOL)
    # at contact the centre is exactly r from the corner, never closer
    gap = math.hypot(s["x"][0] - W / 2, s["y"][0] - WALL_H) - R
    assert -1e-12 < gap < TOL


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("b", [0.0, 0.1, 0.5, 0.9, 0.99])
def test_disc_dropped_on_partition_tip_bounces_about_the_contact_normal(b, alpha):
    g, y0 = 1.0, 15.3
    sim = single_disc(g, alpha)
    set_discs(sim, [W / 2 + b], [y0], [0.0], [0.0])
    # falling from rest at x = W/2 + b: contact when the centre is r from the corner
    y_contact = WALL_H + math.sqrt(R * R - b * b)
    t_contact = math.sqrt(2 * (y0 - y_contact) / g)
    normal = (b / R, (y_contact - WALL_H) / R)
    after = reflect(0.0, -g * t_contact, *normal)
    assert_bounce(sim, t_contact, (W / 2 + b, y_contact), after)
    assert sim.geometry_violations()["partition"] < 0


@pytest.mark.parametrize("alpha", ALPHAS)
def test_vertical_bounces_on_the_tip_repeat_with_the_drop_period(alpha):
    # b = 0: the disc bounces straight up to its starting height, period 2 t_contact
    g, y0 = 1.0, 15.3
    sim = single_disc(g, alpha)
    set_discs(sim, [W / 2], [y0], [0.0], [0.0])
    t_contact = math.sqrt(2 * (y0 - WALL_H - R) / g)
    sim.advance(10 * t_contact)  # contacts at 1, 3, 5, 7, 9 t_contact
    assert sim.event_counts["corner"] == 5
    snap = sim.snapshot()
    assert (snap["x"][0], snap["y"][0], snap["vx"][0]) == pytest.approx(
        (W / 2, y0, 0.0), abs=TOL
    )
    # energy of a free flight is conserved to round-off
    assert abs(snap["vy"][0]) < TOL


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("h", [0.2, 0.7])
def test_disc_grazing_the_tip_without_gravity_reflects_specularly(h, alpha):
    # g = 0: a straight flight leftwards at height wall_h + h, h < r
    speed, x0 = 2.0, 15.0
    sim = single_disc(0.0, alpha)
    set_discs(sim, [x0], [WALL_H + h], [-speed], [0.0])
    x_contact = W / 2 + math.sqrt(R * R - h * h)
    t_contact = (x0 - x_contact) / speed
    after = reflect(-speed, 0.0, (x_contact - W / 2) / R, h / R)
    assert_bounce(sim, t_contact, (x_contact, WALL_H + h), after)
    assert sim.energy()["kinetic"] == pytest.approx(0.5 * speed**2, rel=1e-14)
    assert np.isfinite(sim.time)
