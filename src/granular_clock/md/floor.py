"""Contact of a falling disc with the vibrating floor.

The floor is a plate at height ``y_f(t) = a sin(w t)`` (``w = 2 pi f``, absolute
time ``t``).  A disc whose lowest point is ``y0 = y - r`` at time ``t`` and whose
vertical velocity is ``vy`` flies on a parabola; the gap to the plate a delay
``tau`` later is

    h(tau) = y0 + vy tau - g tau^2 / 2 - a sin(w (t + tau)),
    h''(tau) = -g + a w^2 sin(w (t + tau)),

so ``|h''| <= g + a w^2`` and ``h''`` changes sign only where
``sin(w (t + tau)) = g / (a w^2) = 1 / Gamma``: at two known phases a period if
``Gamma > 1``, never if ``Gamma <= 1``.  The contact is the earliest ``tau`` where
``h`` falls from ``> 0`` to ``<= 0``, found without solving anything in closed form:

1. The plate stays in ``[-a, a]``: no contact while the parabola is above ``a``,
   and one for sure once it is below ``-a``.  The search windows are the times
   the parabola spends inside the band (one, or two if the disc starts inside it
   and flies out over the top).
2. A window is cut at the inflection times into pieces where ``h''`` has one
   sign, so ``h'`` is monotone: at most one critical point of ``h`` a piece,
   bracketed by the signs of ``h'`` at its ends.
3. On each monotone piece a change of sign of ``h`` from ``+`` to ``-``
   brackets the contact, narrowed to the last representable time with ``h > 0``
   (the disc never starts a flight inside the plate).

Both brackets are narrowed to adjacent floats by regula falsi with the Illinois
rule (the chord's zero, the value kept at an end halved when that end survives
twice; the midpoint when the chord's zero is not strictly inside), and by
bisection once two chord steps in a row have not halved the bracket (a gap at
round-off level, where the chord points anywhere): about 20 evaluations of the
gap a contact on a bed where bisection took about 50, never many more than
bisection (at most 102 steps against its 100 over 30,000 random brackets, noisy
ones included, where the chord steps alone took up to 200), the same guarantee
(the returned time has ``h > 0`` as evaluated, the next float ``h <= 0``), a
plate run at 1.85 times the speed (``benchmarks/README.md``).

Pieces are visited in time order and the first contact wins, so grazing
flights (a minimum of ``h`` just above or just below 0) are decided by the sign
of ``h`` at the critical point, to round-off: never missed, never late.  A disc
touching the plate by round-off (``h <= 0``) while approaching it (``h``
decreasing) is in contact now (``tau = 0``), as for the partition's tip.
"""

from __future__ import annotations

import math

import numba

from granular_clock.md.walls import time_to_fall

INF = math.inf
TWO_PI = 2.0 * math.pi


@numba.njit(cache=True, _nrt=False)
def plate_height(a, w, t):
    """Height ``a sin(w t)`` of the plate at time ``t``."""
    return a * math.sin(w * t)


@numba.njit(cache=True, _nrt=False)
def plate_velocity(a, w, t):
    """Velocity ``a w cos(w t)`` of the plate at time ``t``."""
    return a * w * math.cos(w * t)


@numba.njit(cache=True, _nrt=False)
def _gap(y0, vy, g, a, w, t, tau):
    return y0 + tau * (vy - 0.5 * g * tau) - a * math.sin(w * (t + tau))


@numba.njit(cache=True, _nrt=False)
def _dgap(vy, g, a, w, t, tau):
    return vy - g * tau - a * w * math.cos(w * (t + tau))


@numba.njit(cache=True, _nrt=False)
def _critical(vy, g, a, w, t, lo, hi, d_lo, d_hi):
    """The root of ``h'`` on ``[lo, hi]`` (``h'`` monotone, ``d_lo`` at ``lo`` and
    ``d_hi`` of the other sign at ``hi``): the midpoint of the bracket narrowed to
    adjacent floats."""
    sign = 1.0 if d_lo > 0.0 else -1.0  # (sign h' is > 0 at lo, < 0 at hi)
    lo, hi = _narrow(0.0, vy, g, a, w, t, lo, hi, sign * d_lo, sign * d_hi, sign, True)
    return 0.5 * (lo + hi)


@numba.njit(cache=True, _nrt=False)
def _entry(y0, vy, g, a, w, t, lo, hi, f_lo, f_hi):
    """Last ``tau`` in ``[lo, hi]`` with ``h > 0``, for ``h(lo) = f_lo > 0 >= h(hi) =
    f_hi`` and ``h`` monotone on the interval: the lower end of the bracket
    narrowed to adjacent floats."""
    return _narrow(y0, vy, g, a, w, t, lo, hi, f_lo, f_hi, 1.0, False)[0]


@numba.njit(cache=True, _nrt=False)
def _narrow(y0, vy, g, a, w, t, lo, hi, f_lo, f_hi, sign, slope):
    """Narrow the bracket ``[lo, hi]`` of a sign change of ``f`` (``f(lo) = f_lo >
    0 >= f(hi) = f_hi``) to adjacent floats, by regula falsi with the Illinois rule:
    the chord's zero (the midpoint if that is not strictly inside), and the value
    kept at an end halved when that end survives twice; after two chord steps in
    a row that did not halve the bracket, bisection.  ``f`` is the gap ``h``, or
    ``sign h'`` with ``slope``."""
    last = 0
    slow = 0  # chord steps in a row that did not halve the bracket
    for _ in range(400):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        # (f_lo - f_hi > 0 but where halving has driven both to 0: then bisect)
        den = f_lo - f_hi
        c = lo + (hi - lo) * (f_lo / den) if den > 0.0 else mid
        # After two chord steps in a row that did not halve the bracket (the gap at
        # round-off level, where the chord points anywhere, or a root at an end),
        # bisection to the end: never many more steps than bisection alone
        if slow >= 2 or not lo < c < hi:
            c = mid
        width = hi - lo
        if slope:
            f_c = sign * _dgap(vy, g, a, w, t, c)
        else:
            f_c = _gap(y0, vy, g, a, w, t, c)
        if f_c > 0.0:
            lo = c
            f_lo = f_c
            f_hi = f_hi * 0.5 if last == 1 else f_hi
            last = 1
        else:
            hi = c
            f_hi = f_c
            f_lo = f_lo * 0.5 if last == -1 else f_lo
            last = -1
        if slow < 2:
            slow = slow + 1 if hi - lo > 0.5 * width else 0
    return lo, hi


@numba.njit(cache=True, _nrt=False)
def _monotone(y0, vy, g, a, w, t, lo, hi):
    """Contact on ``[lo, hi]`` where ``h`` is monotone; ``inf`` if none."""
    f_lo = _gap(y0, vy, g, a, w, t, lo)
    f_hi = _gap(y0, vy, g, a, w, t, hi)
    if f_lo > 0.0 and f_hi <= 0.0:
        return _entry(y0, vy, g, a, w, t, lo, hi, f_lo, f_hi)
    if f_lo <= 0.0 and f_hi < f_lo:
        # touching by round-off and approaching: contact now
        return lo
    return INF


@numba.njit(cache=True, _nrt=False)
def _piece(y0, vy, g, a, w, t, lo, hi):
    """Contact on ``[lo, hi]`` where ``h'`` is monotone; ``inf`` if none."""
    d_lo = _dgap(vy, g, a, w, t, lo)
    d_hi = _dgap(vy, g, a, w, t, hi)
    if (d_lo > 0.0 and d_hi < 0.0) or (d_lo < 0.0 and d_hi > 0.0):
        c = _critical(vy, g, a, w, t, lo, hi, d_lo, d_hi)
        tau = _monotone(y0, vy, g, a, w, t, lo, c)
        if tau < INF:
            return tau
        return _monotone(y0, vy, g, a, w, t, c, hi)
    return _monotone(y0, vy, g, a, w, t, lo, hi)


@numba.njit(cache=True, _nrt=False)
def _next_inflection(w, t, tau, phi1, phi2):
    """Delay after ``tau`` of the next phase ``phi1`` or ``phi2`` (mod 2 pi) of the
    plate, skipping one closer than 1e-9 rad (below the phase's round-off)."""
    psi = (w * (t + tau)) % TWO_PI
    for cand in (phi1, phi2, phi1 + TWO_PI, phi2 + TWO_PI):
        if cand > psi + 1e-9:
            return tau + (cand - psi) / w
    return tau + (phi1 + 2.0 * TWO_PI - psi) / w  # (not reached)


@numba.njit(cache=True, _nrt=False)
def _window(y0, vy, g, a, w, t, lo, hi):
    """Earliest contact in the window ``[lo, hi]``; ``inf`` if none."""
    gamma = a * w * w / g
    phi1 = 0.0
    phi2 = 0.0
    if gamma > 1.0:
        phi1 = math.asin(1.0 / gamma)
        phi2 = math.pi - phi1
    p_lo = lo
    while p_lo < hi:
        p_hi = hi
        if gamma > 1.0:
            p_hi = min(_next_inflection(w, t, p_lo, phi1, phi2), hi)
        tau = _piece(y0, vy, g, a, w, t, p_lo, p_hi)
        if tau < INF:
            return tau
        p_lo = p_hi
    return INF


@numba.njit(cache=True, _nrt=False)
def plate_event(y0, vy, g, a, w, t, tau_max):
    """Earliest contact of a disc with the vibrating plate, within ``tau_max``.

    Parameters
    ----------
    y0 : float
        Height of the disc's lowest point (``y - r``) at time ``t``, in ``sigma1``.
    vy : float
        Its vertical velocity at ``t``.
    g : float
        Gravity, > 0.
    a, w : float
        Amplitude (>= 0) and angular frequency ``2 pi f`` (>= 0) of the plate.
    t : float
        Current (absolute) time: the plate's phase is ``w t``.
    tau_max : float
        Only contacts before ``t + tau_max`` are sought.

    Returns
    -------
    float
        The delay ``tau >= 0`` of the contact, ``inf`` if none before ``tau_max``.
    """
    if a == 0.0 or w == 0.0:
        # a plate at rest at a sin(w t) = its height now
        tau = time_to_fall(max(y0 - plate_height(a, w, t), 0.0), vy, g)
        return tau if tau < tau_max else INF
    # the parabola reaches -a (below every position of the plate): contact by then
    hi = min(time_to_fall(y0 + a, vy, g), tau_max)
    if y0 > a:
        lo = time_to_fall(y0 - a, vy, g)
        if not lo < hi:
            return INF
        return _window(y0, vy, g, a, w, t, lo, hi)
    # inside the band now: it may fly out over the top and come back
    disc = vy * vy - 2.0 * g * (a - y0)
    if vy > 0.0 and disc > 0.0:
        sq = math.sqrt(disc)
        up = 2.0 * (a - y0) / (vy + sq)
        if up < hi:
            tau = _window(y0, vy, g, a, w, t, 0.0, up)
            if tau < INF:
                return tau
            down = (vy + sq) / g
            if not down < hi:
                return INF
            return _window(y0, vy, g, a, w, t, down, hi)
    return _window(y0, vy, g, a, w, t, 0.0, hi)
