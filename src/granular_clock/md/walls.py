"""Contact times with the fixed objects of the box.

The box is ``[0, W] x [0, H]`` with gravity ``g`` along -y.  A partition of zero
thickness stands at ``x = W/2`` from the floor up to ``wall_h``; its faces are
flat walls valid only below ``wall_h`` and its top end point ``(W/2, wall_h)`` is
a corner that discs hit as a disc/point contact.  All times returned are delays
``tau >= 0`` from the current time, ``inf`` if the contact never happens.
"""

from __future__ import annotations

import math

import numba

INF = math.inf

#: relative margin of the height bound of :func:`corner_event` (the heights' round-off
#: is ~1e-16 relative; a contact is never rejected by less than this)
CORNER_MARGIN = 1e-9

# wall codes stored as the partner of a WALL event
WALL_LEFT = 0
WALL_RIGHT = 1
WALL_FLOOR = 2
WALL_CEILING = 3
PARTITION_LEFT_FACE = 4  # hit from the left (disc in box L)
PARTITION_RIGHT_FACE = 5  # hit from the right (disc in box R)


@numba.njit(cache=True, _nrt=False)
def time_to_rise(h, vy, g):
    """Earliest ``tau`` with ``vy tau - g tau^2 / 2 = h`` for ``h >= 0``; ``inf`` if the
    apex stays below or the disc is not rising."""
    if vy <= 0.0:
        return INF
    disc = vy * vy - 2.0 * g * h
    if disc < 0.0:
        return INF
    return 2.0 * h / (vy + math.sqrt(disc))


@numba.njit(cache=True, _nrt=False)
def time_to_fall(h, vy, g):
    """``tau >= 0`` with ``vy tau - g tau^2 / 2 = -h`` for ``h >= 0`` (the descending
    root), cancellation-safe; ``inf`` if never (``g = 0`` and ``vy >= 0``)."""
    if g > 0.0:
        if vy >= 0.0:
            return (vy + math.sqrt(vy * vy + 2.0 * g * h)) / g
        return 2.0 * h / (math.sqrt(vy * vy + 2.0 * g * h) - vy)
    if vy < 0.0:
        return h / (-vy)
    return INF


@numba.njit(cache=True, _nrt=False)
def flat_wall_event(x, y, vx, vy, r, W, H, wall_h, g):
    """Earliest contact with side walls, floor, ceiling and partition faces.

    Returns ``(tau, code)`` with ``code`` one of the ``WALL_*``/``PARTITION_*``
    constants, ``(inf, -1)`` if none.
    """
    best = INF
    code = -1
    # side walls
    if vx < 0.0:
        tau = max(x - r, 0.0) / (-vx)
        if tau < best:
            best = tau
            code = WALL_LEFT
    elif vx > 0.0:
        tau = max(W - r - x, 0.0) / vx
        if tau < best:
            best = tau
            code = WALL_RIGHT
    # floor
    tau = time_to_fall(max(y - r, 0.0), vy, g)
    if tau < best:
        best = tau
        code = WALL_FLOOR
    # ceiling
    tau = time_to_rise(max(H - r - y, 0.0), vy, g)
    if tau < best:
        best = tau
        code = WALL_CEILING
    # partition faces: linear in x, valid if the centre is below wall_h at contact
    if wall_h > 0.0:
        half = 0.5 * W
        if x < half and vx > 0.0:
            gap = half - r - x
            if gap >= 0.0 or y <= wall_h:
                tau = max(gap, 0.0) / vx
                if tau < best and y + vy * tau - 0.5 * g * tau * tau <= wall_h:
                    best = tau
                    code = PARTITION_LEFT_FACE
        elif x >= half and vx < 0.0:
            gap = x - half - r
            if gap >= 0.0 or y <= wall_h:
                tau = max(gap, 0.0) / (-vx)
                if tau < best and y + vy * tau - 0.5 * g * tau * tau <= wall_h:
                    best = tau
                    code = PARTITION_RIGHT_FACE
    return best, code


@numba.njit(cache=True, _nrt=False)
def _poly(c0, c1, c2, c3, c4, t):
    return c0 + t * (c1 + t * (c2 + t * (c3 + t * c4)))


@numba.njit(cache=True, _nrt=False)
def _dpoly(c1, c2, c3, c4, t):
    return c1 + t * (2.0 * c2 + t * (3.0 * c3 + t * 4.0 * c4))


@numba.njit(cache=True, _nrt=False)
def _bisect_dpoly(c1, c2, c3, c4, lo, hi):
    """Root of the cubic f' on [lo, hi] where it changes sign."""
    flo = _dpoly(c1, c2, c3, c4, lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        fm = _dpoly(c1, c2, c3, c4, mid)
        if (fm > 0.0) == (flo > 0.0):
            lo = mid
            flo = fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


@numba.njit(cache=True, _nrt=False)
def _entry_root(c0, c1, c2, c3, c4, lo, hi):
    """Largest ``tau`` in ``[lo, hi]`` with ``f > 0`` just before ``f`` reaches 0, for
    ``f(lo) > 0 >= f(hi)`` and ``f`` monotone on the interval: the last moment
    before contact, so the disc never ends up inside the corner."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if _poly(c0, c1, c2, c3, c4, mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo


@numba.njit(cache=True, _nrt=False)
def corner_event(x, y, vx, vy, r, px, py, g, tau_max):
    """Earliest contact of a disc (centre ``(x, y)``, radius ``r``) with the point
    ``(px, py)`` before ``tau_max``; ``inf`` if none.

    ``f(tau) = |d(tau)|^2 - r^2`` is a quartic (gravity) in ``tau``.  It is never
    solved in closed form: the roots of ``f''`` (a quadratic) split the search
    window into pieces where ``f'`` is monotone, their sign changes give the
    critical points of ``f``, and on each monotone piece of ``f`` a change of sign
    from + to - brackets the contact, refined by bisection to round-off.
    """
    a0 = x - px
    b0 = y - py
    h = 0.5 * g
    # window where |x(tau) - px| <= r (contact impossible outside)
    lo = 0.0
    hi = tau_max
    if vx > 0.0:
        lo = max(lo, (-r - a0) / vx)
        hi = min(hi, (r - a0) / vx)
    elif vx < 0.0:
        lo = max(lo, (r - a0) / vx)
        hi = min(hi, (-r - a0) / vx)
    elif abs(a0) > r:
        return INF
    if hi == INF:
        # vx == 0: the centre moves on a vertical line; bound the search by the
        # time it falls r below the corner (it cannot meet it from below without
        # overlapping the partition face)
        hi = min(tau_max, time_to_fall(max(b0 + r, 0.0), vy, g))
        if hi == INF:
            return INF
    if not lo < hi:
        return INF
    # nor where the centre's height stays more than r from the corner's: most
    # discs whose flight passes the corner's abscissa do so far above or below it,
    # and the bound costs a few operations where the quartic's search below costs
    # hundreds (the margin is far above the round-off of the heights)
    y_lo = b0 + lo * (vy - h * lo)
    y_hi = b0 + hi * (vy - h * hi)
    y_min = min(y_lo, y_hi)
    y_max = max(y_lo, y_hi)
    if h > 0.0 and lo * g < vy < hi * g:
        y_max = b0 + 0.5 * vy * vy / g
    margin = r + CORNER_MARGIN * (1.0 + abs(py))
    if y_min > margin or y_max < -margin:
        return INF
    c0 = a0 * a0 + b0 * b0 - r * r
    c1 = 2.0 * (a0 * vx + b0 * vy)
    c2 = vx * vx + vy * vy - 2.0 * b0 * h
    c3 = -2.0 * vy * h
    c4 = h * h
    # overlapping now (round-off) and approaching: contact now
    if lo == 0.0 and c0 <= 0.0:
        if c1 < 0.0:
            return 0.0
    # breakpoints: roots of f' inside (lo, hi), found between the roots of f''.
    # Fixed-size and allocation-free: an absent split or root repeats the point
    # before it, and the empty interval it makes is never a sign change.
    # f''/2 = c2 + 3 c3 t + 6 c4 t^2
    qa = 6.0 * c4
    qb = 3.0 * c3
    qc = c2
    r1 = INF
    r2 = INF
    if qa != 0.0:
        disc = qb * qb - 4.0 * qa * qc
        if disc > 0.0:
            sq = math.sqrt(disc)
            q = -0.5 * (qb + math.copysign(sq, qb))
            r1 = q / qa
            r2 = qc / q if q != 0.0 else r1
            if r1 > r2:
                r1, r2 = r2, r1
    elif qb != 0.0:
        r1 = -qc / qb
    s1 = r1 if lo < r1 < hi else lo
    s2 = r2 if lo < r2 < hi else s1
    q1 = _critical_point(c1, c2, c3, c4, lo, s1, lo)
    q2 = _critical_point(c1, c2, c3, c4, s1, s2, q1)
    q3 = _critical_point(c1, c2, c3, c4, s2, hi, q2)
    tau = _contact_on(c0, c1, c2, c3, c4, lo, q1)
    if tau == INF:
        tau = _contact_on(c0, c1, c2, c3, c4, q1, q2)
    if tau == INF:
        tau = _contact_on(c0, c1, c2, c3, c4, q2, q3)
    if tau == INF:
        tau = _contact_on(c0, c1, c2, c3, c4, q3, hi)
    return tau


@numba.njit(cache=True, _nrt=False)
def _critical_point(c1, c2, c3, c4, s_lo, s_hi, previous):
    """The root of ``f'`` in ``[s_lo, s_hi]`` if ``f'`` changes sign there, else
    ``previous`` (the last point found: an empty interval)."""
    d_lo = _dpoly(c1, c2, c3, c4, s_lo)
    d_hi = _dpoly(c1, c2, c3, c4, s_hi)
    if (d_lo > 0.0 and d_hi < 0.0) or (d_lo < 0.0 and d_hi > 0.0):
        return _bisect_dpoly(c1, c2, c3, c4, s_lo, s_hi)
    return previous


@numba.njit(cache=True, _nrt=False)
def _contact_on(c0, c1, c2, c3, c4, p_lo, p_hi):
    """Contact time on a piece ``[p_lo, p_hi]`` where ``f`` is monotone; ``inf`` if
    none."""
    f_lo = _poly(c0, c1, c2, c3, c4, p_lo)
    f_hi = _poly(c0, c1, c2, c3, c4, p_hi)
    if f_lo > 0.0 and f_hi <= 0.0:
        return _entry_root(c0, c1, c2, c3, c4, p_lo, p_hi)
    if f_lo <= 0.0 and f_hi < f_lo:
        # in contact by round-off and starting to approach (a disc resting on
        # the tip that bounced off too slowly to clear the round-off gap):
        # contact now, or gravity would carry it through the corner
        return p_lo
    return INF
