"""Memory layout of the engine state: column numbers of the packed per-disc rows
and of the static grid description.

Per-disc data live in one row-major buffer, one row of ``ROW`` 8-byte words per
disc, aligned on 64-byte cache lines.  The engine sees it through two views of
the same memory, ``fdisc`` (float64) and ``idisc`` (int64), each column being
either a float or an integer one, so a compiled function takes a handful of
arguments rather than thirty.  The row is three cache lines, grouped by use:

line 0: ``X, Y, VX, VY, T_LOCAL, RADIUS, NXT, COUNTER``
    all that a neighbour scan reads of a candidate: position and velocity at the
    disc's own time ``T_LOCAL`` (flights are lazy), radius, the next disc of its
    cell list, and its counter of velocity changes (event invalidation);
line 1: ``EV_T, EV_KIND, EV_PARTNER, EV_PCOUNT, CX, CY, SPECIES, PRV``
    the pending event (time, kind, partner, the partner's counter when
    predicted), the base cell, the species and the previous disc of the cell list;
line 2: ``T_LAST, MASS, PAIR_T, WALL_T, PAIR_PARTNER, PAIR_PCOUNT, WALL_CODE``
    time of the last contact of any kind (TC model), mass, the earliest
    disc--disc contact of the last neighbour scan (time, partner, its counter),
    the earliest flat-wall contact (time, which wall); one word spare.

A disc whose event is processed is thus three cache lines, and a candidate of a
neighbour scan one (they count for large systems, whose state does not fit in
cache).

Saved states (checkpoints) keep the unpacked tables ``fdisc`` float64 ``[N, NF]``
(columns :data:`FDISC_NAMES`) and ``idisc`` int64 ``[N, NI]`` (columns
:data:`IDISC_NAMES`): :mod:`granular_clock.md.state` converts.

``grid`` int64
    ``[nx, ny, S, level_mult[S], level_nx[S], level_ny[S], level_off[S],
    reach_k[S*S]]``: see :mod:`granular_clock.md.cells`.
"""

from __future__ import annotations

X, Y, VX, VY, T_LOCAL, RADIUS, NXT, COUNTER = range(8)
EV_T, EV_KIND, EV_PARTNER, EV_PCOUNT, CX, CY, SPECIES, PRV = range(8, 16)
T_LAST, MASS, PAIR_T, WALL_T, PAIR_PARTNER, PAIR_PCOUNT, WALL_CODE = range(16, 23)
ROW = 24
ROW_ALIGN = 64  # bytes

# the saved tables: their column names and where each sits in a packed row
FDISC_NAMES = ("x", "y", "vx", "vy", "t_local", "radius", "mass", "t_last", "ev_t",
               "pair_t", "wall_t")
FDISC_COLUMNS = (X, Y, VX, VY, T_LOCAL, RADIUS, MASS, T_LAST, EV_T, PAIR_T, WALL_T)
NF = len(FDISC_NAMES)
IDISC_NAMES = ("species", "counter", "cx", "cy", "nxt", "prv", "ev_kind", "ev_partner",
               "ev_pcount", "pair_partner", "pair_pcount", "wall_code")
IDISC_COLUMNS = (SPECIES, COUNTER, CX, CY, NXT, PRV, EV_KIND, EV_PARTNER, EV_PCOUNT,
                 PAIR_PARTNER, PAIR_PCOUNT, WALL_CODE)
NI = len(IDISC_NAMES)

# grid header
G_NX, G_NY, G_S = range(3)
G_HEADER = 3
