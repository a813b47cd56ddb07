"""The vibrating floor: exact contact times with the plate ``a sin(w t)``, the
impact rule, and a single disc on the plate (the textbook bouncing ball)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import python_version

from granular_clock.config import SimulationConfig, Species
from granular_clock.md import layout
from granular_clock.md.engine import plate_bounce
from granular_clock.md.floor import plate_event
from granular_clock.md.simulation import REST_GAP, Simulation

G = 1.0


def gap(y0, vy, a, w, t, tau):
    """The gap to the plate a delay ``tau`` later (numpy, vectorised over tau)."""
    return y0 + vy * tau - 0.5 * G * tau * tau - a * np.sin(w * (t + tau))


def first_crossing(y0, vy, a, w, t, horizon, n=100_001):
    """Earliest sample of a dense grid where the gap is <= 0, refined by bisection
    between it and the sample before; ``inf`` if none within ``horizon``."""
    taus = np.linspace(0.0, horizon, n)
    h = gap(y0, vy, a, w, t, taus)
    hits = np.flatnonzero(h <= 0.0)
    if hits.size == 0:
        return math.inf
    k = hits[0]
    if k == 0:
        return 0.0
    lo, hi = taus[k - 1], taus[k]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if gap(y0, vy, a, w, t, mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo


def test_plate_contact_matches_dense_sampling_of_the_gap():
    """Random flights (above, inside and below the plate's band, rising and falling,
    Gamma from 0.2 to 6, large absolute times) against a scan of the gap on 1e5
    points refined by bisection.  A dense scan can only miss a dip shallower than
    its resolution, which the tolerance (1e-7 of the flight) allows for: the
    kernel must find the first crossing the scan sees, no later and no earlier."""
    rng = np.random.default_rng(11)
    kernel = python_version(plate_event)
    checked = 0
    for _ in range(150):
        f = rng.uniform(0.2, 3.0)
        w = 2 * math.pi * f
        gamma = rng.uniform(0.2, 6.0)
        a = gamma * G / w**2
        t = rng.uniform(0.0, 1e4)
        y0 = a * math.sin(w * t) + rng.uniform(0.0, 6.0 * a) * rng.choice([1e-3, 1.0])
        vy = rng.normal() * a * w * 2
        tau = kernel(y0, vy, G, a, w, t, math.inf)
        horizon = (vy + math.sqrt(vy * vy + 2 * G * (y0 + a))) / G  # below -a by then
        expected = first_crossing(y0, vy, a, w, t, horizon * 1.001)
        assert math.isfinite(tau), (y0, vy, a, w, t)
        assert tau == pytest.approx(expected, abs=1e-7 * max(horizon, 1.0)), (y0, vy, a, w, t)
        # never inside the plate before or at the contact
        assert gap(y0, vy, a, w, t, tau) >= -1e-12
        checked += 1
    assert checked == 150


def test_contact_is_the_last_float_before_the_plate_even_where_the_gap_is_noise():
    """The contact time is narrowed to adjacent floats: the gap (as the kernel
    evaluates it) is > 0 at the returned time and <= 0 one float later.  Flights
    starting 1e-12 to 1e-6 above the plate at phases ``w t`` up to 6e5 rad, where
    the gap near contact is round-off and a chord points anywhere: 3,000 of them.
    (The bisection fallback of ``floor._narrow`` bounds the work there, which this
    does not see: regula falsi alone also ends adjacent, in up to 200 steps.)"""
    from granular_clock.md import floor

    rng = np.random.default_rng(21)
    checked = 0
    for _ in range(3000):
        a = float(rng.choice([0.05, 0.5, 2.0]))
        w = 2 * math.pi * rng.uniform(0.05, 1.0)
        t = rng.uniform(0.0, 1e5)
        y0 = a * math.sin(w * t) + float(rng.choice([1e-12, 1e-9, 1e-6])) * rng.random()
        vy = rng.normal() * float(rng.choice([0.01, 0.3, 2.0]))
        tau = plate_event(y0, vy, G, a, w, t, math.inf)
        if not 0.0 < tau < math.inf:
            continue
        assert floor._gap(y0, vy, G, a, w, t, tau) > 0.0, (y0, vy, a, w, t)
        after = float(np.nextafter(tau, math.inf))
        assert floor._gap(y0, vy, G, a, w, t, after) <= 0.0, (y0, vy, a, w, t, tau)
        checked += 1
    assert checked > 2000


def test_narrowing_survives_values_halved_to_zero():
    """Both ends' values at 0 (the Illinois halving can underflow; never seen in a
    run): the step falls back to the midpoint instead of dividing 0 by 0 (which
    raises in compiled code), and the bracket shrinks inside the one given."""
    from granular_clock.md import floor

    for narrow in (floor._narrow, python_version(floor._narrow)):
        lo, hi = narrow(0.0, 0.0, G, 0.5, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, False)
        assert 0.0 <= lo < hi < 1e-100


@pytest.mark.parametrize("depth", [1e-9, -1e-9, 1e-6, -1e-6])
def test_grazing_flights(depth):
    """A flight tangent to the plate: gap ``depth`` at its minimum ``tau_c``, placed
    where the plate accelerates upward faster than g over the whole flight so far
    (``h'' > 0`` on ``[0, tau_c]``: the gap falls monotonically to the minimum).
    With ``depth < 0`` the disc touches the plate just before the tangency (within
    ``sqrt(2 |depth| / h'')`` of it), with ``depth > 0`` it clears it and meets the
    plate only later."""
    rng = np.random.default_rng(5)
    kernel = python_version(plate_event)
    done = 0
    while done < 40:
        f = rng.uniform(0.5, 2.0)
        w = 2 * math.pi * f
        gamma = rng.uniform(2.0, 6.0)
        a = gamma * G / w**2
        phi1 = math.asin(1 / gamma)
        phi2 = math.pi - phi1
        phase = rng.uniform(phi1 + 0.3 * (phi2 - phi1), phi2 - 0.1 * (phi2 - phi1))
        tau_c = rng.uniform(0.2, 0.9) * (phase - phi1) / w
        t = (phase + 2 * math.pi * int(rng.integers(0, 100))) / w - tau_c
        vy = G * tau_c + a * w * math.cos(w * (t + tau_c))
        y0 = depth - vy * tau_c + 0.5 * G * tau_c**2 + a * math.sin(w * (t + tau_c))
        curvature = -G + a * w * w * math.sin(w * (t + tau_c))
        if gap(y0, vy, a, w, t, 0.0) <= 10 * abs(depth):
            continue  # starts too close to the plate to tell
        tau = kernel(y0, vy, G, a, w, t, math.inf)
        width = math.sqrt(2 * abs(depth) / curvature)
        if depth < 0:
            assert tau_c - 1.5 * width <= tau <= tau_c, (tau, tau_c, width)
        else:
            assert tau > tau_c + width, (tau, tau_c, width)
            assert gap(y0, vy, a, w, t, tau) >= -1e-12
        done += 1


def test_disc_resting_on_the_plate():
    """A disc on the plate that just left it with the minimal relative speed
    ``v_min``, at every phase: its next contact is found, after a positive delay
    no longer than the time the plate's largest acceleration ``g + a w^2`` needs to
    close the gap (``2 v_min / g`` bounds it from below when the plate cannot pull
    ahead faster than g)."""
    kernel = python_version(plate_event)
    v_min = math.sqrt(2 * G * REST_GAP)
    for gamma in (0.3, 0.9):
        w = 2 * math.pi
        a = gamma * G / w**2
        for t in np.linspace(0.0, 1.0, 37):
            y0 = a * math.sin(w * t)
            vy = a * w * math.cos(w * t) + v_min
            tau = kernel(y0, vy, G, a, w, t, math.inf)
            assert 2 * v_min / (G + a * w * w) * 0.99 <= tau <= 2 * v_min / (G - a * w * w) * 1.01
            assert gap(y0, vy, a, w, t, tau) >= -1e-15


def test_impact_rule():
    """``v' - u = -e (v - u)`` and at least ``v_min`` faster than the plate."""
    bounce = python_version(plate_bounce)
    assert bounce(-2.0, 0.5, 0.8, 1e-5) == pytest.approx(0.5 + 0.8 * 2.5)
    assert bounce(-2.0, 0.5, 0.0, 1e-5) == pytest.approx(0.5 + 1e-5)
    assert bounce(0.5 - 1e-7, 0.5, 0.5, 1e-5) == pytest.approx(0.5 + 1e-5)


# -- a single disc on the plate ------------------------------------------------------------
def bouncing_ball(gamma, e, t0, v0, n_impacts, f=1.0):
    """Impact times and plate velocities of one disc (diameter 1) leaving the plate
    at time ``t0`` with velocity ``v0``, event by event."""
    w = 2 * math.pi * f
    a = gamma * G / w**2
    config = SimulationConfig(
        species=(Species("ball", 1, 1.0),), W=10.0, H=30.0, compartments=1, g=G,
        floor="vibrating", floor_amplitude=a, floor_frequency=f, floor_restitution=e,
        alpha=1.0, t_c=0.0, duration=1e9)
    sim = Simulation(config)
    sim.set_discs(np.array([5.0]), np.array([0.5 + a * math.sin(w * t0)]), np.array([0.0]),
                  np.array([v0]), t=t0)
    times, heights = [], []
    while len(times) < n_impacts:
        t_ev = float(sim.state["fdisc"][0, layout.EV_T])
        kind = int(sim.state["idisc"][0, layout.EV_KIND])
        code = int(sim.state["idisc"][0, layout.EV_PARTNER])
        sim.advance(t_ev)
        heights.append(sim.snapshot()["y"][0] - 0.5 - sim.floor_height())
        if kind == 2 and code == 2:
            times.append(t_ev)
    return np.array(times), a, w, np.array(heights)


def period_one(gamma, e, n=1):
    """The period-n orbit (flight time n/f, f = 1): a disc leaves the plate with
    ``g T / 2`` and meets it with ``-g T / 2`` at the same phase, so the rule
    ``v' - u = -e (v - u)`` fixes the plate's velocity there:
    ``u = (g T / 2) (1 - e) / (1 + e)``, i.e. ``cos(phi) = pi n (1 - e) / (Gamma (1 + e))``
    (it exists for Gamma above ``pi n (1 - e) / (1 + e)``)."""
    T = float(n)
    u = 0.5 * G * T * (1 - e) / (1 + e)
    return u, T


def _off_period_one(gamma, e=0.8):
    """400 bounces of a disc started 0.05 rad off the period-1 orbit (the right
    speed at the wrong phase): ``(times, a, w, heights, u, T)``."""
    u, T = period_one(gamma, e)
    w = 2 * math.pi
    a = gamma * G / w**2
    phi = math.acos(u / (a * w))
    times, a, w, heights = bouncing_ball(gamma, e, (phi + 0.05) / w,
                                         0.5 * G * T + a * w * math.cos(phi + 0.05), 400)
    return times, a, w, heights, u, T


@pytest.mark.parametrize("gamma", [0.5, 0.7, 0.9])
def test_bouncing_ball_locks_to_the_plate_period(gamma):
    """e = 0.8: the period-1 orbit exists for Gamma > pi 0.2 / 1.8 = 0.35 and is
    stable up to about sqrt(1 + 0.35^2) = 1.06 (high-bounce map: the orbit loses
    stability where Gamma sin(phi) = 1).  Started 0.05 rad off it (the right
    speed at the wrong phase), the disc locks: flight times equal to the plate
    period and the plate velocity at impact the analytic one, to 1e-9 (the
    perturbation decays by sqrt(e) = 0.89 a bounce, 1e-15 after 300)."""
    times, a, w, heights, u, T = _off_period_one(gamma)
    flights = np.diff(times[-50:])
    assert np.allclose(flights, T, atol=1e-9)
    assert np.allclose(a * w * np.cos(w * times[-50:]), u, atol=1e-9)
    assert np.all(np.sin(w * times[-50:]) > 0)  # the stable branch: plate decelerating
    assert heights.min() >= -1e-12


@pytest.mark.parametrize("gamma", [1.1, 1.2])
def test_bouncing_ball_period_doubles(gamma):
    """Past the loss of stability (about 1.06 for e = 0.8) the flights alternate
    between two times T1 != T2 with T1 + T2 = 2 plate periods (period 2), for a
    disc started 0.05 rad off the now unstable period-1 orbit (from farther away
    it can end on other attractors, e.g. a period-3 orbit at these Gamma)."""
    times, a, w, heights, u, T = _off_period_one(gamma)
    flights = np.diff(times[-51:])
    assert np.allclose(flights[:-1] + flights[1:], 2 * T, atol=1e-9)
    assert np.allclose(flights[2:], flights[:-2], atol=1e-9)
    assert abs(flights[0] - flights[1]) > 0.1
    assert heights.min() >= -1e-12


def test_bouncing_ball_chatters_and_rests_at_low_gamma():
    """Gamma = 0.3 < pi 0.2 / 1.8 (no periodic orbit) with e = 0.8: dropped onto the
    plate the disc bounces lower and lower (chattering) and then rides the plate,
    leaving it with ``v_min`` at each contact (the rule of docs/geometry.md): it
    stays within a few ``REST_GAP`` of the plate and never below it."""
    gamma, e = 0.3, 0.8
    times, a, w, heights = bouncing_ball(gamma, e, 0.0, 1.0, 3000)
    flights = np.diff(times)
    assert flights[0] > 10 * flights[-1]
    late = heights[-500:]
    v_min = math.sqrt(2 * G * REST_GAP)
    # the highest hop with relative speed v_min and the least effective gravity
    hop = v_min**2 / (2 * G * (1 - gamma))
    assert late.max() <= 2 * hop
    assert heights.min() >= -1e-12
