"""Memory layout of the engine state: column numbers of the packed per-disc rows
and of the static grid description.

Per-disc data live in one row-major buffer, one row of ``ROW`` 8-byte words (two
64-byte cache lines) per disc, rows aligned on cache lines.  The engine sees it
through two views of the same memory, ``fdisc`` (float64, ``[N, ROW]``) and
``idisc`` (int32, ``[N, 2 ROW]``), each column being either a float or an
integer one, so a compiled function takes a handful of arguments rather than
thirty.  The row is grouped by use:

line 0: ``X, Y, VX, VY, T_LOCAL, RADIUS`` (float), ``NXT, COUNTER, PRV, SPECIES`` (int32)
    all that a neighbour scan reads of a candidate: position and velocity at the
    disc's own time ``T_LOCAL`` (flights are lazy), radius, the next disc of its
    cell list, its counter of velocity changes (event invalidation); and the
    previous disc of the list and the species;
line 1: ``EV_T, PAIR_T, WALL_T, T_LAST`` (float), ``EV_KIND, EV_PARTNER,
EV_PCOUNT, CX, CY, PAIR_PARTNER, PAIR_PCOUNT, WALL_CODE`` (int32)
    the pending event (time, kind, partner, the partner's counter when
    predicted), the earliest disc--disc contact of the last neighbour scan, the
    earliest flat-wall contact, the time of the last contact of any kind (TC
    model), the base cell.

A disc whose event is processed is thus two adjacent cache lines, and a
candidate of a neighbour scan one (they count for large systems, whose state
does not fit in cache).  Masses are the species' (``fp``, see
``granular_clock.md.engine``). Counters are 32-bit and wrap: they are only compared for equality,
and an event goes stale after one change.

Saved states (checkpoints) keep the unpacked tables ``fdisc`` float64 ``[N, NF]``
(columns [`FDISC_NAMES`][granular_clock.md.layout.FDISC_NAMES], the masses included) and ``idisc``
int64 ``[N, NI]`` (columns [`IDISC_NAMES`][granular_clock.md.layout.IDISC_NAMES]):
``granular_clock.md.state`` converts.

``grid`` int64
    ``[nx, ny, S, level_mult[S], level_nx[S], level_ny[S], level_off[S],
    reach_k[S*S]]``: see [`granular_clock.md.cells`][granular_clock.md.cells].
"""

from __future__ import annotations

# float64 columns (8-byte words)
X, Y, VX, VY, T_LOCAL, RADIUS = range(6)
EV_T, PAIR_T, WALL_T, T_LAST = range(8, 12)
# int32 columns (4-byte units): line 0 from byte 48, line 1 from byte 96
NXT, COUNTER, PRV, SPECIES = range(12, 16)
EV_KIND, EV_PARTNER, EV_PCOUNT, CX, CY, PAIR_PARTNER, PAIR_PCOUNT, WALL_CODE = range(24, 32)
ROW = 16
ROW_ALIGN = 64  # bytes

# the saved tables: their column names and where each sits in a packed row
# (the masses, None here, come from the species)
FDISC_NAMES = ("x", "y", "vx", "vy", "t_local", "radius", "mass", "t_last", "ev_t",
               "pair_t", "wall_t")
FDISC_COLUMNS = (X, Y, VX, VY, T_LOCAL, RADIUS, None, T_LAST, EV_T, PAIR_T, WALL_T)
NF = len(FDISC_NAMES)
IDISC_NAMES = ("species", "counter", "cx", "cy", "nxt", "prv", "ev_kind", "ev_partner",
               "ev_pcount", "pair_partner", "pair_pcount", "wall_code")
IDISC_COLUMNS = (SPECIES, COUNTER, CX, CY, NXT, PRV, EV_KIND, EV_PARTNER, EV_PCOUNT,
                 PAIR_PARTNER, PAIR_PCOUNT, WALL_CODE)
NI = len(IDISC_NAMES)

# grid header
G_NX, G_NY, G_S = range(3)
G_HEADER = 3

# the float parameter vector ``fp`` of the engine: scalars first, then the species'
# masses (``fp[P_MASS + s]``), then the box's tables (built once in Python by
# [`granular_clock.md.geometry`][granular_clock.md.geometry]): ``P_NSEG`` partition segments from
# ``fp[P_SEG]`` on, three numbers each (``x, bottom, top``, sorted by ``x`` then
# ``bottom``; ``-inf``/``+inf`` for an end on the floor/ceiling), and ``P_NCORNER``
# corners (end points inside the box) from ``fp[P_CORNER]`` on, two numbers each
# (``x, y``), then from ``fp[P_COLS]`` on one row of ``geometry.COLUMN_WIDTH``
# numbers per column of the base grid (``geometry.column_table``: which corners
# and segments a disc in that column can reach).  Counts and offsets are stored
# as floats (exact integers).
(P_W, P_H, P_WALL_H, P_G, P_TG, P_ALPHA, P_TC, P_C0, P_THERMAL, P_VMIN, P_VIBRATING,
 P_FA, P_FOMEGA, P_FE, P_NSEG, P_SEG, P_NCORNER, P_CORNER, P_COLS) = range(19)
N_FLOAT_PARAMS = 19
P_MASS = N_FLOAT_PARAMS
