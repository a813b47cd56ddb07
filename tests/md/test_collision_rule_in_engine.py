"""The engine's disc--disc collisions, one by one, against independent computations.

``test_contact_kernels.py`` checks the kernels alone; here the compiled event loop
itself is checked, through the public API (``Simulation.advance`` with a budget of
one collision stops right after it, ``snapshot`` reads every disc):

* two hand-placed discs of unequal masses collide at the analytic contact time
  with the analytic post-collision velocities of the smooth inelastic rule
  (momentum conserved, normal relative velocity reversed and scaled by
  ``alpha``, energy ``(1 - alpha^2)/2 mu vn^2`` lost);
* a small dissipative bidisperse gas with unequal masses, followed collision by
  collision by a brute-force event-driven reference (every pair and every wall
  checked at every event, the TC model applied with its own clocks): each of the
  engine's collisions happens at the reference's time, between the reference's
  pair, with the reference's velocities and energy loss, and the TC model acts on
  the collisions the reference says it does (a good part of them by design).

The reference restarts from the engine's state after each collision, so the two
differ only by the round-off of one step, not by the chaotic growth of
differences along a trajectory: agreement is asserted to 1e-9 (absolute, on
positions of order 10, speeds of order 1 and times up to ~1e3), while the worst
differences seen are ~1e-13.  A real mistake is far larger: a contact late by a
relative 1e-5 is 1e-5 off in time, a missed pair or a wrong normal, mass or
restitution O(1) off in the velocities.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation

TOL = 1e-9


# -- two hand-placed discs -------------------------------------------------------------
@pytest.mark.parametrize("alpha", [0.6, 1.0])
@pytest.mark.parametrize("heavy_moves", [False, True])
def test_hand_placed_unequal_discs_collide_as_the_analytic_rule_says(alpha, heavy_moves):
    config = SimulationConfig(
        species=(Species("light", 1, 1.0, 1.0), Species("heavy", 1, 2.0, 4.0)),
        W=40.0, H=40.0, g=0.0, partition_height=0.0, floor="elastic", alpha=alpha,
        initial="random", seed=0,
    )
    sim = Simulation(config)
    m = np.array([1.0, 4.0])
    sigma = 0.5 * (1.0 + 2.0)
    x = np.array([10.0, 20.0])
    y = np.array([20.3, 20.0])  # off-centre: an oblique collision
    vx = np.array([0.3, -2.0]) if heavy_moves else np.array([2.0, -0.3])
    vy = np.array([0.1, -0.05])
    sim.set_discs(x, y, vx, vy, t=1.5)
    # contact: |dr + dv tau| = sigma, the earlier root
    dr = np.array([x[0] - x[1], y[0] - y[1]])
    dv = np.array([vx[0] - vx[1], vy[0] - vy[1]])
    a, b, c = dv @ dv, dr @ dv, dr @ dr - sigma**2
    tau = (-b - math.sqrt(b * b - a * c)) / a
    n = (dr + dv * tau) / sigma  # unit normal from disc 1 to disc 0 at contact
    vn = dv @ n
    assert vn < 0
    mu = m[0] * m[1] / (m[0] + m[1])
    impulse = (1.0 + alpha) * mu * vn  # along n: disc 0 loses it, disc 1 gains it
    v0 = np.array([vx[0], vy[0]]) - impulse / m[0] * n
    v1 = np.array([vx[1], vy[1]]) + impulse / m[1] * n

    assert sim.advance(1e3, max_collisions=1)
    assert sim.time == pytest.approx(1.5 + tau, abs=TOL)
    s = sim.snapshot()
    got0, got1 = np.array([s["vx"][0], s["vy"][0]]), np.array([s["vx"][1], s["vy"][1]])
    assert got0 == pytest.approx(v0, abs=TOL)
    assert got1 == pytest.approx(v1, abs=TOL)
    # the laws the rule stands for, checked on the engine's output
    assert m[0] * got0 + m[1] * got1 == pytest.approx(m[0] * np.array([vx[0], vy[0]])
                                                       + m[1] * np.array([vx[1], vy[1]]),
                                                       abs=TOL)
    assert (got0 - got1) @ n == pytest.approx(-alpha * vn, abs=TOL)
    before = 0.5 * float(m @ (vx**2 + vy**2))
    after = 0.5 * float(m @ (s["vx"] ** 2 + s["vy"] ** 2))
    assert before - after == pytest.approx(0.5 * (1 - alpha**2) * mu * vn**2, abs=TOL)
    assert sim.geometry_violations()["overlap"] == pytest.approx(0.0, abs=TOL)
    # they separate: no second collision before both have met a wall
    sim.advance(1.5 + tau + 2.0)
    assert sim.collisions == 1


# -- a small gas against a brute-force reference -------------------------------------------
def reference_next_collision(t, x, y, vx, vy, r, m, t_last, W, H, alpha, t_c):
    """Brute-force event-driven run, without gravity, in a ``W x H`` box with elastic
    walls, from time ``t`` to the next disc--disc collision.

    Every pair's contact time (the earlier root of ``|dr + dv tau| = r_i + r_j``)
    and every disc's wall times are recomputed at every event.  ``t_last``
    (updated in place) holds each disc's last contact, disc or wall, for the TC
    model.  Returns the collision's time, the pair, whether it was made elastic by
    the TC model, the normal relative velocity before it, the reduced mass and the
    discs' state right after it.
    """
    x, y, vx, vy = x.copy(), y.copy(), vx.copy(), vy.copy()
    iu, ju = np.triu_indices(x.shape[0], 1)
    sigma = r[iu] + r[ju]
    while True:
        dx, dy = x[iu] - x[ju], y[iu] - y[ju]
        dvx, dvy = vx[iu] - vx[ju], vy[iu] - vy[ju]
        b = dx * dvx + dy * dvy
        a = dvx * dvx + dvy * dvy
        c = dx * dx + dy * dy - sigma * sigma
        disc = b * b - a * c
        meet = (b < 0) & (disc > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(meet, (-b - np.sqrt(np.where(meet, disc, 0.0))) / a, np.inf)
            tx = np.where(vx > 0, (W - r - x) / vx, np.where(vx < 0, (r - x) / vx, np.inf))
            ty = np.where(vy > 0, (H - r - y) / vy, np.where(vy < 0, (r - y) / vy, np.inf))
        tau = np.where((c <= 0) & (b < 0), 0.0, tau)  # round-off overlap, approaching
        k, qx, qy = int(np.argmin(tau)), int(np.argmin(tx)), int(np.argmin(ty))
        dt = max(min(tau[k], tx[qx], ty[qy]), 0.0)
        x += vx * dt
        y += vy * dt
        t += dt
        if tau[k] <= min(tx[qx], ty[qy]):
            i, j = int(iu[k]), int(ju[k])
            d = math.hypot(x[i] - x[j], y[i] - y[j])
            ex, ey = (x[i] - x[j]) / d, (y[i] - y[j]) / d
            vn = (vx[i] - vx[j]) * ex + (vy[i] - vy[j]) * ey
            tc = t - t_last[i] < t_c or t - t_last[j] < t_c
            e = 1.0 if tc else alpha
            mu = m[i] * m[j] / (m[i] + m[j])
            p = (1.0 + e) * mu * vn
            vx[i] -= p / m[i] * ex
            vy[i] -= p / m[i] * ey
            vx[j] += p / m[j] * ex
            vy[j] += p / m[j] * ey
            t_last[i] = t_last[j] = t
            return t, (i, j), tc, vn, mu, x, y, vx, vy
        if tx[qx] <= ty[qy]:
            vx[qx] = -vx[qx]
            t_last[qx] = t
        else:
            vy[qy] = -vy[qy]
            t_last[qy] = t


ALPHA = 0.97
T_C = 1.0


def test_dissipative_unequal_mass_gas_matches_brute_force_collision_by_collision():
    # 16 small (d 1, m 1) and 4 big (d 2, m 3) discs, area fraction 0.1.  The mean
    # free time starts near 2 and grows as the gas cools (T falls ~5-fold over the
    # run), so t_c = 1 makes the TC model act on about 40 % of the collisions:
    # plenty of both kinds, and of TC collisions where only one disc's clock is
    # recent.
    config = SimulationConfig(
        species=(Species("small", 16, 1.0, 1.0), Species("big", 4, 2.0, 3.0)),
        W=16.0, H=16.0, g=0.0, partition_height=0.0, floor="elastic", alpha=ALPHA, t_c=T_C,
        initial="random", initial_velocity_temperature=1.0, seed=5,
    )
    sim = Simulation(config)
    m, r = sim.mass, sim.radius
    t_last = np.full(sim.n, -np.inf)
    n_collisions = 800
    tc_collisions = 0
    pairs = set()
    s = sim.snapshot()
    for _ in range(n_collisions):
        t0, kinetic0 = sim.time, 0.5 * float(m @ (s["vx"] ** 2 + s["vy"] ** 2))
        t, pair, tc, vn, mu, x, y, vx, vy = reference_next_collision(
            t0, s["x"], s["y"], s["vx"], s["vy"], r, m, t_last, config.W, config.H,
            ALPHA, T_C,
        )
        # a budget of one more collision: the engine stops right after its next one
        assert sim.advance(t + 1.0, max_collisions=sim.collisions + 1), (
            f"the engine made no collision where the reference has pair {pair} at t = {t}")
        assert sim.time == pytest.approx(t, abs=TOL), (pair, t0)
        s = sim.snapshot()
        for key, ref in (("x", x), ("y", y), ("vx", vx), ("vy", vy)):
            worst = int(np.argmax(np.abs(s[key] - ref)))
            assert s[key][worst] == pytest.approx(ref[worst], abs=TOL), (key, worst, pair, t)
        # the energy the collision took: (1 - e^2)/2 mu vn^2, e = alpha or 1 (TC)
        e = 1.0 if tc else ALPHA
        kinetic = 0.5 * float(m @ (s["vx"] ** 2 + s["vy"] ** 2))
        assert kinetic0 - kinetic == pytest.approx(0.5 * (1 - e * e) * mu * vn * vn, abs=TOL)
        tc_collisions += tc
        pairs.add(pair)
    counts = sim.event_counts
    assert counts["tc_elastic"] == tc_collisions
    assert 0.2 * n_collisions < tc_collisions < 0.8 * n_collisions
    assert counts["floor"] + counts["wall"] > 200  # walls took part (and reset TC clocks)
    # small-small, small-big and big-big pairs all collided, many pairs in all
    kinds = {(config.species[sim.species[i]].name, config.species[sim.species[j]].name)
             for i, j in pairs}
    assert {("small", "small"), ("small", "big"), ("big", "big")} <= kinds
    assert len(pairs) > 100
