"""Free flight under gravity: exact parabolas between events.

Each disc carries its own clock ``t_local``: its stored position and velocity are
those at ``t_local`` and are brought forward only when the disc takes part in an
event (delayed states), so a free flight costs nothing.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def position_at(x, y, vx, vy, t_local, i, t, g):
    """Position and velocity of disc ``i`` at time ``t`` (state arrays not modified).

    Returns ``(x, y, vx, vy)`` with ``y(t) = y + vy dt - g dt^2 / 2``.
    """
    dt = t - t_local[i]
    return (
        x[i] + vx[i] * dt,
        y[i] + vy[i] * dt - 0.5 * g * dt * dt,
        vx[i],
        vy[i] - g * dt,
    )


@numba.njit(cache=True)
def advance(x, y, vx, vy, t_local, i, t, g):
    """Bring disc ``i``'s stored state forward to time ``t`` (in place)."""
    dt = t - t_local[i]
    if dt != 0.0:
        x[i] += vx[i] * dt
        y[i] += vy[i] * dt - 0.5 * g * dt * dt
        vy[i] -= g * dt
        t_local[i] = t
