"""Memory layout of the engine state: column numbers of the packed per-disc arrays
and of the static grid description.

Per-disc data live in two row-major arrays, one row per disc, so that everything
the event loop reads about a neighbour sits in one or two cache lines and a
compiled function takes a handful of arguments rather than thirty:

``fdisc`` float64 ``[N, NF]``
    ``X, Y, VX, VY``: position and velocity at the disc's own time ``T_LOCAL``
    (flights are lazy); ``RADIUS``, ``MASS``; ``T_LAST``: time of its last
    contact of any kind (TC model); ``EV_T``: time of its pending event;
    ``PAIR_T``: its earliest disc--disc contact from the last neighbour scan;
    ``WALL_T``: its earliest flat-wall contact.
``idisc`` int64 ``[N, NI]``
    ``SPECIES``; ``COUNTER``: velocity changes so far (event invalidation);
    ``CX, CY``: base cell; ``NXT, PRV``: cell-list links; ``EV_KIND``,
    ``EV_PARTNER``, ``EV_PCOUNT``: the pending event, its partner and the
    partner's counter when predicted; ``PAIR_PARTNER``, ``PAIR_PCOUNT``: same for
    the remembered contact; ``WALL_CODE``: which flat wall.
``grid`` int64
    ``[nx, ny, S, level_mult[S], level_nx[S], level_ny[S], level_off[S],
    reach_k[S*S]]``: see :mod:`granular_clock.md.cells`.
"""

from __future__ import annotations

X, Y, VX, VY, T_LOCAL, RADIUS, MASS, T_LAST, EV_T, PAIR_T, WALL_T = range(11)
NF = 11
FDISC_NAMES = ("x", "y", "vx", "vy", "t_local", "radius", "mass", "t_last", "ev_t",
               "pair_t", "wall_t")

(SPECIES, COUNTER, CX, CY, NXT, PRV, EV_KIND, EV_PARTNER, EV_PCOUNT, PAIR_PARTNER,
 PAIR_PCOUNT, WALL_CODE) = range(12)
NI = 12
IDISC_NAMES = ("species", "counter", "cx", "cy", "nxt", "prv", "ev_kind", "ev_partner",
               "ev_pcount", "pair_partner", "pair_pcount", "wall_code")

# grid header
G_NX, G_NY, G_S = range(3)
G_HEADER = 3
