"""The branch-free ``crossing_event`` and ``pair_contact_time`` return, bit for bit,
what the plain if/else versions they replaced return (kept here as references),
on random and adversarial inputs: zeros of both signs, exact cell edges and their
neighbouring floats, grid borders, g = 0, overlaps, grazing pairs."""

from __future__ import annotations

import math

import numba
import numpy as np

from granular_clock.md.cells import crossing_event
from granular_clock.md.pair import pair_contact_time

INF = math.inf


def reference_crossing(x, y, vx, vy, cx, cy, c0, nx, ny, g):
    best = INF
    code = -1
    if vx > 0.0 and cx < nx - 1:
        best = max((cx + 1) * c0 - x, 0.0) / vx
        code = 1
    elif vx < 0.0 and cx > 0:
        best = max(x - cx * c0, 0.0) / (-vx)
        code = 0
    tau = INF
    up = False
    if vy > 0.0 and cy < ny - 1:
        h = max((cy + 1) * c0 - y, 0.0)
        disc = vy * vy - 2.0 * g * h
        if disc >= 0.0:
            tau = 2.0 * h / (vy + math.sqrt(disc))
            up = True
    if not up and cy > 0:
        h = max(y - cy * c0, 0.0)
        if g > 0.0:
            if vy >= 0.0:
                tau = (vy + math.sqrt(vy * vy + 2.0 * g * h)) / g
            else:
                tau = 2.0 * h / (math.sqrt(vy * vy + 2.0 * g * h) - vy)
        elif vy < 0.0:
            tau = h / (-vy)
    if tau < best:
        best = tau
        code = 3 if up else 2
    return best, code


def reference_pair(dx, dy, dvx, dvy, sigma):
    b = dx * dvx + dy * dvy
    if b >= 0.0:
        return INF
    c = dx * dx + dy * dy - sigma * sigma
    if c <= 0.0:
        return 0.0
    a = dvx * dvx + dvy * dvy
    disc = b * b - a * c
    if disc <= 0.0:
        return INF
    return c / (-b + math.sqrt(disc))


def _loop_crossing(f):
    @numba.njit
    def run(x, y, vx, vy, cx, cy, c0, nx, ny, g, out_t, out_k):
        for k in range(x.shape[0]):
            out_t[k], out_k[k] = f(x[k], y[k], vx[k], vy[k], cx[k], cy[k], c0, nx, ny, g[k])
    return run


def _loop_pair(f):
    @numba.njit
    def run(dx, dy, dvx, dvy, sigma, out):
        for k in range(dx.shape[0]):
            out[k] = f(dx[k], dy[k], dvx[k], dvy[k], sigma[k])
    return run


def _sprinkle(rng, values, specials, share):
    out = values.copy()
    pick = rng.random(values.size) < share
    out[pick] = rng.choice(specials, pick.sum())
    return out


def _bits_equal(a, b):
    return np.array_equal(a.view(np.int64), b.view(np.int64))


def test_crossing_event_is_the_if_else_version_bit_for_bit():
    rng = np.random.default_rng(11)
    n = 200_000
    nx, ny, c0 = 8, 6, 1.7
    cx = rng.integers(0, nx, n)
    cy = rng.integers(0, ny, n)
    on_edge = rng.random((2, n)) < 0.3
    fx = np.where(on_edge[0], rng.choice([0.0, 1.0, 0.5], n), rng.random(n))
    fy = np.where(on_edge[1], rng.choice([0.0, 1.0, 0.5], n), rng.random(n))
    x = (cx + fx) * c0
    y = (cy + fy) * c0
    nudge = rng.random(n) < 0.1
    x[nudge] = np.nextafter(x[nudge], rng.choice([-np.inf, np.inf], nudge.sum()))
    specials = np.array([0.0, -0.0, 1e-300, -1e-300, 1e-9, -1e-9, 1e6, -1e6])
    vx = _sprinkle(rng, rng.normal(0.0, 3.0, n), specials, 0.2)
    vy = _sprinkle(rng, rng.normal(0.0, 3.0, n), specials, 0.2)
    g = rng.choice([0.0, 1.0, 1e-3, 50.0], n)
    results = []
    for f in (crossing_event, numba.njit(reference_crossing)):
        out_t = np.empty(n)
        out_k = np.empty(n, dtype=np.int64)
        _loop_crossing(f)(x, y, vx, vy, cx, cy, c0, nx, ny, g, out_t, out_k)
        results.append((out_t, out_k))
    (t_new, k_new), (t_ref, k_ref) = results
    assert _bits_equal(t_new, t_ref)
    np.testing.assert_array_equal(k_new, k_ref)
    # every branch of the reference was exercised
    assert {0, 1, 2, 3, -1} <= set(np.unique(k_ref).tolist())


def test_pair_contact_time_is_the_if_else_version_bit_for_bit():
    rng = np.random.default_rng(12)
    n = 200_000
    sigma = rng.choice([1.0, 4.5, 8.0], n)
    angle = rng.uniform(0.0, 2 * np.pi, n)
    # separations from overlapping to far, with exact contact and grazing paths
    dist = sigma * rng.choice([1.0, 1.0 - 1e-12, 1.0 + 1e-12, 0.5, 2.0, 10.0], n)
    dist = np.where(rng.random(n) < 0.5, dist, sigma * rng.uniform(0.0, 20.0, n))
    dx = dist * np.cos(angle)
    dy = dist * np.sin(angle)
    specials = np.array([0.0, -0.0, 1e-300, 1e-12, -1e-12])
    dvx = _sprinkle(rng, rng.normal(0.0, 5.0, n), specials, 0.1)
    dvy = _sprinkle(rng, rng.normal(0.0, 5.0, n), specials, 0.1)
    tangent = rng.random(n) < 0.05  # grazing: relative velocity along the tangent
    dvx[tangent], dvy[tangent] = -dy[tangent], dx[tangent]
    results = []
    for f in (pair_contact_time, numba.njit(reference_pair)):
        out = np.empty(n)
        _loop_pair(f)(dx, dy, dvx, dvy, sigma, out)
        results.append(out)
    assert _bits_equal(results[0], results[1])
    assert np.isinf(results[1]).any() and (results[1] == 0.0).any()
    assert (np.isfinite(results[1]) & (results[1] > 0)).any()
