"""Contact-time kernels, through their pure-Python path, against brute force.

Each kernel is compared with a root found independently: a fine scan of the
contact function for its first sign change, refined by ``brentq`` to 1e-14.  The
kernels claim round-off accuracy, so the tolerance is 1e-9 (absolute, on times of
order 1), far above double round-off and far below any real mistake (a wrong
root, a missed window, a sign slip are all O(1) errors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import python_version
from scipy.optimize import brentq

from granular_clock.md.cells import CROSS_DOWN, CROSS_LEFT, CROSS_RIGHT, CROSS_UP, crossing_event
from granular_clock.md.pair import collide_pair, pair_contact_time
from granular_clock.md.walls import (
    PARTITION_LEFT_FACE,
    PARTITION_RIGHT_FACE,
    WALL_CEILING,
    WALL_FLOOR,
    WALL_LEFT,
    WALL_RIGHT,
    corner_event,
    flat_wall_event,
)

TOL = 1e-9


def first_entry(f, t_max: float, n_grid: int = 20001) -> float:
    """Brute force: first ``t`` in ``[0, t_max]`` where ``f`` goes from > 0 to <= 0."""
    t = np.linspace(0.0, t_max, n_grid)
    values = f(t)
    below = np.nonzero(values <= 0.0)[0]
    if below.size == 0:
        return math.inf
    k = int(below[0])
    if k == 0:
        return 0.0
    return brentq(f, t[k - 1], t[k], xtol=1e-14, rtol=1e-15)


# -- disc--disc ------------------------------------------------------------------------
def test_pair_contact_time_matches_brute_force_root():
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(400):
        sigma = rng.uniform(0.5, 5.0)
        angle = rng.uniform(0, 2 * np.pi)
        dist = sigma + rng.exponential(2.0)
        dx, dy = dist * np.cos(angle), dist * np.sin(angle)
        dvx, dvy = rng.normal(size=2) * 3.0

        def f(t, dx=dx, dy=dy, dvx=dvx, dvy=dvy, sigma=sigma):
            return (dx + dvx * t) ** 2 + (dy + dvy * t) ** 2 - sigma**2

        # |dr + dv t| is smallest at t* = -dr.dv/|dv|^2: the contact, if any, is before
        t_star = -(dx * dvx + dy * dvy) / (dvx**2 + dvy**2)
        expected = first_entry(f, t_star) if t_star > 0 else math.inf
        got = python_version(pair_contact_time)(dx, dy, dvx, dvy, sigma)
        if math.isinf(expected):
            assert math.isinf(got)
        else:
            hits += 1
            assert got == pytest.approx(expected, abs=TOL)
    assert hits > 50  # the sample exercises both outcomes


def test_pair_overlapping_by_round_off_collides_now_only_if_approaching():
    sigma = 1.0
    dx = sigma * (1 - 1e-13)
    assert python_version(pair_contact_time)(dx, 0.0, -1.0, 0.3, sigma) == 0.0
    assert math.isinf(python_version(pair_contact_time)(dx, 0.0, +1.0, 0.3, sigma))
    # exactly touching and grazing-separating: no event in the past or now
    assert math.isinf(python_version(pair_contact_time)(sigma, 0.0, 0.0, 1.0, sigma))


@pytest.mark.parametrize("alpha", [1.0, 0.9, 0.5])
@pytest.mark.parametrize("masses", [(1.0, 1.0), (1.0, 4.0)])
def test_collision_rule_conserves_momentum_and_restitutes_normal_velocity(alpha, masses):
    rng = np.random.default_rng(2)
    mass = np.array(masses)
    for _ in range(50):
        vx, vy = rng.normal(size=2), rng.normal(size=2)
        angle = rng.uniform(0, 2 * np.pi)
        ex, ey = np.cos(angle), np.sin(angle)
        vn = (vx[0] - vx[1]) * ex + (vy[0] - vy[1]) * ey
        vt = -(vx[0] - vx[1]) * ey + (vy[0] - vy[1]) * ex
        p = (mass @ vx, mass @ vy)
        kinetic = 0.5 * mass @ (vx**2 + vy**2)
        python_version(collide_pair)(vx, vy, mass, 0, 1, ex, ey, alpha)
        vn_after = (vx[0] - vx[1]) * ex + (vy[0] - vy[1]) * ey
        vt_after = -(vx[0] - vx[1]) * ey + (vy[0] - vy[1]) * ex
        assert (mass @ vx, mass @ vy) == pytest.approx(p, abs=1e-12)
        assert vt_after == pytest.approx(vt, abs=1e-12)  # smooth discs
        if vn < 0:
            assert vn_after == pytest.approx(-alpha * vn, abs=1e-12)
            mu = mass[0] * mass[1] / mass.sum()
            loss = 0.5 * mu * (1 - alpha**2) * vn**2
            assert 0.5 * mass @ (vx**2 + vy**2) == pytest.approx(kinetic - loss, abs=1e-12)
        else:
            assert vn_after == vn  # separating pairs are left alone


# -- the partition's top end point -------------------------------------------------------
def corner_cases(rng, n):
    """Discs around a corner at the origin, aimed so that many hit it."""
    for _ in range(n):
        r = rng.uniform(0.5, 4.0)
        g = rng.choice([0.0, 1.0, 1.0, 2.5])
        while True:
            x, y = rng.uniform(-8, 8), rng.uniform(-1, 10)
            if math.hypot(x, y) > r * 1.001 and not (y < 0 and abs(x) < r):
                break
        # aim at a random point near the corner, with a random speed
        tx, ty = rng.uniform(-r, r), rng.uniform(-0.5 * r, r)
        speed = rng.uniform(0.2, 6.0)
        norm = math.hypot(tx - x, ty - y)
        vx, vy = speed * (tx - x) / norm, speed * (ty - y) / norm
        if rng.random() < 0.15:
            vx = 0.0  # vertical flights take their own branch
        yield x, y, vx, vy, r, g


def test_corner_event_matches_fine_scan_of_the_quartic():
    rng = np.random.default_rng(3)
    tau_max = 6.0
    hits = misses = 0
    for x, y, vx, vy, r, g in corner_cases(rng, 300):
        def f(t, x=x, y=y, vx=vx, vy=vy, r=r, g=g):
            return (x + vx * t) ** 2 + (y + vy * t - 0.5 * g * t * t) ** 2 - r * r

        expected = first_entry(f, tau_max, n_grid=200001)
        got = python_version(corner_event)(x, y, vx, vy, r, 0.0, 0.0, g, tau_max)
        if math.isinf(expected):
            misses += 1
            # a root the scan missed would be a contact of depth below the grid's
            # resolution: check the kernel's answer is a real touch if it claims one
            if not math.isinf(got):
                assert abs(f(got)) < 1e-6 * r * r
        else:
            hits += 1
            assert got == pytest.approx(expected, abs=TOL)
            assert f(got) > -1e-12  # never inside the corner at the contact time
    assert hits > 80 and misses > 30


def test_corner_event_respects_tau_max_and_round_off_overlap():
    corner = python_version(corner_event)
    # falling straight onto the corner from height 3, radius 1: contact at y = 1
    tau = math.sqrt(2 * 2.0)
    assert corner(0.0, 3.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 10.0) == pytest.approx(tau, abs=TOL)
    assert math.isinf(corner(0.0, 3.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, tau - 1e-3))
    # overlapping by round-off: approaching collides now, separating is left alone
    y = 1.0 - 1e-13
    assert corner(0.0, y, 0.0, -0.5, 1.0, 0.0, 0.0, 1.0, 10.0) == 0.0
    assert corner(0.0, y, 0.0, 0.5, 1.0, 0.0, 0.0, 1.0, 10.0) > 0.5


def test_corner_event_height_bound_keeps_contacts_at_the_apex():
    """The quick rejection by height (centre more than r above or below the corner
    over the whole abscissa window) must look at the apex: here the flight is more
    than r below the corner (the lower end of a segment above a window) at both ends
    of the window and reaches 0.7 r below it at its apex."""
    corner = python_version(corner_event)
    # r = 1, g = 1, vx = 1 from x = -3: the window |x| <= 1 is t in [2, 4], the apex
    # (vy = 3) at t = 3, x = 0; the heights are -1.2 at both ends and -0.7 at the apex
    x, y, vx, vy, r, g = -3.0, -5.2, 1.0, 3.0, 1.0, 1.0

    def f(t):
        return (x + vx * t) ** 2 + (y + vy * t - 0.5 * g * t * t) ** 2 - r * r

    expected = first_entry(f, 6.0, n_grid=200001)
    assert 2.0 < expected < 3.0
    assert corner(x, y, vx, vy, r, 0.0, 0.0, g, 6.0) == pytest.approx(expected, abs=TOL)
    # the same flight 0.6 lower misses (apex 1.3 below): no contact, as the scan says
    lower = y - 0.6
    assert math.isinf(first_entry(
        lambda t: (x + vx * t) ** 2 + (lower + vy * t - 0.5 * g * t * t) ** 2 - r * r, 6.0))
    assert math.isinf(corner(x, lower, vx, vy, r, 0.0, 0.0, g, 6.0))


def test_corner_event_grazing_decided_by_the_distance_not_the_height_bound():
    """A vertical flight at |x - px| = 0.5 rising to within r of the corner above
    it by 1e-7 touches it; 1e-7 short, it does not (both far inside the height
    bound's margin, so the quartic decides)."""
    corner = python_version(corner_event)
    reach = math.sqrt(1.0 - 0.25)  # |y - py| at contact
    for d, touches in ((1e-7, True), (-1e-7, False)):
        apex = -reach + d
        vy = 2.0  # g = 1: rises vy^2 / 2 = 2 to the apex
        tau = corner(0.5, apex - 2.0, 0.0, vy, 1.0, 0.0, 0.0, 1.0, 10.0)
        assert math.isinf(tau) != touches
        if touches:
            assert tau == pytest.approx(2.0, abs=1e-3)


# -- flat walls ----------------------------------------------------------------------------
def test_flat_wall_event_matches_brute_force():
    W, H, wall_h = 20.0, 15.0, 7.0
    rng = np.random.default_rng(4)
    checked = set()
    for _ in range(400):
        r = rng.uniform(0.2, 2.0)
        g = rng.choice([0.0, 1.0])
        x = rng.uniform(r, W - r)
        y = rng.uniform(r, H - r)
        if abs(x - W / 2) < r and y < wall_h + r:
            continue  # on the partition: not a valid state
        vx, vy = rng.normal(size=2) * 4
        tau, code = python_version(flat_wall_event)(x, y, vx, vy, r, W, H, wall_h, g)

        def height(t, y=y, vy=vy, g=g):
            return y + vy * t - 0.5 * g * t * t

        candidates = {
            WALL_LEFT: first_entry(lambda t, x=x, vx=vx, r=r: x + vx * t - r, 60.0),
            WALL_RIGHT: first_entry(lambda t, x=x, vx=vx, r=r: W - r - (x + vx * t), 60.0),
            WALL_FLOOR: first_entry(lambda t, r=r, h=height: h(t) - r, 60.0),
            WALL_CEILING: first_entry(lambda t, r=r, h=height: H - r - h(t), 60.0),
        }
        # partition faces: the centre reaches x = W/2 -+ r while below wall_h
        for face, side in ((PARTITION_LEFT_FACE, -1.0), (PARTITION_RIGHT_FACE, 1.0)):
            if (x < W / 2) == (side < 0):
                t_face = first_entry(
                    lambda t, x=x, vx=vx, r=r, s=side: s * (x + vx * t - W / 2) - r, 60.0
                )
                if t_face < math.inf and height(t_face) <= wall_h:
                    candidates[face] = t_face
        expected_code = min(candidates, key=candidates.get)
        expected = candidates[expected_code]
        if math.isinf(expected):
            assert math.isinf(tau)
            continue
        assert tau == pytest.approx(expected, abs=TOL)
        assert code == expected_code
        checked.add(code)
    assert checked == {WALL_LEFT, WALL_RIGHT, WALL_FLOOR, WALL_CEILING,
                       PARTITION_LEFT_FACE, PARTITION_RIGHT_FACE}


# -- cell crossings ------------------------------------------------------------------------
def test_crossing_event_matches_brute_force():
    c0, nx, ny = 1.5, 8, 6
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(400):
        cx, cy = int(rng.integers(0, nx)), int(rng.integers(0, ny))
        x = (cx + rng.random()) * c0
        y = (cy + rng.random()) * c0
        vx, vy = rng.normal(size=2) * 3
        g = rng.choice([0.0, 1.0, 5.0])
        tau, code = python_version(crossing_event)(x, y, vx, vy, cx, cy, c0, nx, ny, g)

        def height(t, y=y, vy=vy, g=g):
            return y + vy * t - 0.5 * g * t * t

        # leaving through an edge into a neighbouring cell of the grid (never out of it)
        def abscissa(t, x=x, vx=vx):
            return x + vx * t

        right, left = (cx + 1) * c0, cx * c0
        top, bottom = (cy + 1) * c0, cy * c0
        candidates = {}
        if cx < nx - 1:
            candidates[CROSS_RIGHT] = first_entry(lambda t, e=right, a=abscissa: e - a(t), 40.0)
        if cx > 0:
            candidates[CROSS_LEFT] = first_entry(lambda t, e=left, a=abscissa: a(t) - e, 40.0)
        if cy < ny - 1:
            candidates[CROSS_UP] = first_entry(lambda t, e=top, h=height: e - h(t), 40.0)
        if cy > 0:
            candidates[CROSS_DOWN] = first_entry(lambda t, e=bottom, h=height: h(t) - e, 40.0)
        expected = min(candidates.values(), default=math.inf)
        if math.isinf(expected):
            assert math.isinf(tau)
            continue
        assert tau == pytest.approx(expected, abs=TOL)
        assert candidates[code] == pytest.approx(expected, abs=TOL)
        seen.add(code)
    assert seen == {CROSS_LEFT, CROSS_RIGHT, CROSS_UP, CROSS_DOWN}
