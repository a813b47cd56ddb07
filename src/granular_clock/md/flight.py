"""Free flight under gravity: exact parabolas between events.

Each disc carries its own clock ``T_LOCAL``: its stored position and velocity are
those at that time and are brought forward only when the disc takes part in an
event (delayed states), so a free flight costs nothing.
"""

from __future__ import annotations

import numba

from granular_clock.md.layout import T_LOCAL, VX, VY, X, Y


@numba.njit(cache=True, _nrt=False)
def advance(fd, i, t, g):
    """Bring disc ``i``'s stored flight forward to time ``t`` (in place)."""
    dt = t - fd[i, T_LOCAL]
    if dt != 0.0:
        fd[i, X] += fd[i, VX] * dt
        fd[i, Y] += fd[i, VY] * dt - 0.5 * g * dt * dt
        fd[i, VY] -= g * dt
        fd[i, T_LOCAL] = t


@numba.njit(cache=True, _nrt=False)
def position_at(fd, i, t, g):
    """Position and velocity ``(x, y, vx, vy)`` of disc ``i`` at time ``t``."""
    dt = t - fd[i, T_LOCAL]
    return (
        fd[i, X] + fd[i, VX] * dt,
        fd[i, Y] + fd[i, VY] * dt - 0.5 * g * dt * dt,
        fd[i, VX],
        fd[i, VY] - g * dt,
    )
