"""Disc--disc contact prediction and the inelastic collision rule.

Two discs feel the same gravity, so their relative motion is a straight line and
the contact time is the earlier root of ``|dr + dv tau| = sigma``, computed in the
cancellation-safe form ``tau = c / (-b + sqrt(b^2 - a c))``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from granular_clock.md.branchless import opaque

INF = math.inf


@numba.njit(cache=True, _nrt=False)
def pair_contact_time(dx, dy, dvx, dvy, sigma):
    """Time until discs at separation ``(dx, dy)`` with relative velocity ``(dvx, dvy)``
    come within ``sigma`` (sum of radii); ``inf`` if never.

    A pair found slightly overlapping (round-off) and approaching collides now
    (``0``); one separating is left alone.
    """
    b = dx * dvx + dy * dvy
    c = dx * dx + dy * dy - sigma * sigma
    a = dvx * dvx + dvy * dvy
    disc = b * b - a * c
    # Whether the pair approaches (b < 0) is a coin toss in a gas: one jump on the
    # combined test (rarely taken: approaching and either overlapping or meeting)
    # replaces the three in turn, with the same outcome for every input
    overlap = c <= 0.0
    go = np.int64(not (b >= 0.0)) & (np.int64(overlap) | np.int64(not (disc <= 0.0)))
    if opaque(go) != 0:
        if overlap:
            return 0.0
        return c / (-b + math.sqrt(disc))
    return INF


@numba.njit(cache=True, _nrt=False)
def pair_impulse(vn, mi, mj, restitution):
    """Velocity changes along the normal for a collision with normal relative
    velocity ``vn < 0``: disc ``i`` loses ``ji * eps``, disc ``j`` gains ``jj * eps``.

    ``ji = (1 + alpha) m_j / (m_i + m_j) vn`` (and ``i <-> j``): with equal
    masses, ``(1 + alpha)/2 vn``, the paper's eq. (1).
    """
    impulse = (1.0 + restitution) * vn / (mi + mj)
    return impulse * mj, impulse * mi


@numba.njit(cache=True, _nrt=False)
def collide_pair(vx, vy, mass, i, j, ex, ey, restitution):
    """Apply the smooth inelastic collision rule to discs ``i`` and ``j`` in place.

    ``(ex, ey)`` is the unit vector from ``j`` to ``i``.  With equal masses this is
    the paper's eq. (1): ``v_i' = v_i - (1+alpha)/2 (eps.v_ij) eps``.  For unequal
    masses the momentum-conserving generalisation is used.  Returns the normal
    relative velocity ``eps.v_ij`` before the collision (negative when approaching);
    nothing changes if it is not negative.
    """
    vn = (vx[i] - vx[j]) * ex + (vy[i] - vy[j]) * ey
    if vn >= 0.0:
        return vn
    ji, jj = pair_impulse(vn, mass[i], mass[j], restitution)
    vx[i] -= ji * ex
    vy[i] -= ji * ey
    vx[j] += jj * ex
    vy[j] += jj * ey
    return vn
