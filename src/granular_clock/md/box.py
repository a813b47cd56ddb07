"""Contact times with the flat walls of a box described by data.

The box is ``[0, W] x [0, H]``, gravity ``g`` along -y.  Its partitions are a table
of vertical segments of zero thickness (``x, bottom, top``), read from the float
parameter vector ``fp`` (layout in ``granular_clock.md.layout``, built by
[`granular_clock.md.geometry`][granular_clock.md.geometry]): a new layout needs no new kernel code.
The faces of a segment are flat walls valid while the disc's centre is between its ends; the ends
inside the box are corners ([`walls.corner_event`][granular_clock.md.walls.corner_event]), handled
by the engine. The floor is fixed at ``y = 0`` or, vibrating, a plate at ``a sin(w t)``
([`granular_clock.md.floor`][granular_clock.md.floor]).

With one segment ``x = W/2`` from the floor to ``wall_h`` and a fixed floor,
[`box_wall_event`][granular_clock.md.box.box_wall_event] does the very operations of
[`granular_clock.md.walls.flat_wall_event`][granular_clock.md.walls.flat_wall_event] (the paper's
box), so the trajectories of the default system are bit for bit those of the one-partition engine.
"""

from __future__ import annotations

import math

import numba

from granular_clock.md.floor import plate_event
from granular_clock.md.geometry import COL_SEG_LEFT_END, COL_SEG_RIGHT, COLUMN_WIDTH
from granular_clock.md.layout import (
    P_COLS,
    P_G,
    P_H,
    P_NSEG,
    P_SEG,
    P_W,
)
from granular_clock.md.walls import (
    PARTITION_LEFT_FACE,
    PARTITION_RIGHT_FACE,
    WALL_CEILING,
    WALL_FLOOR,
    WALL_LEFT,
    WALL_RIGHT,
    time_to_fall,
    time_to_rise,
)

INF = math.inf

#: a table of at most this many segments (or corners) is scanned whole: the
#: look-up of a column's range costs as much as the scan (the paper's box has one
#: segment and one corner, and runs the very code of the one-partition engine)
SHORT_TABLE = 2


@numba.njit(cache=True, _nrt=False)
def face_code(segment, side):
    """The wall code of a segment's face: ``side`` 0 for the face seen from the
    left (a disc at ``x < x_s``), 1 for the one seen from the right."""
    return PARTITION_LEFT_FACE + 2 * segment + side


@numba.njit(cache=True, _nrt=False)
def box_wall_event(x, y, vx, vy, r, t, fp, plate=None, cx=-1):
    """Earliest contact with the side walls, floor, ceiling and partition faces.

    Parameters
    ----------
    x, y, vx, vy : float
        The disc's centre and velocity at time ``t``.
    r : float
        Its radius.
    t : float
        Current (absolute) time (the vibrating plate's phase).
    fp : ndarray
        The engine's float parameters and box tables.
    plate : ndarray or None
        ``[a, w, e]`` of a vibrating floor, ``None`` for a fixed one (a type of
        its own: the compiled loop of a fixed floor has no plate code at all).
    cx : int
        The disc's base-grid column: the face scans then start at the column's
        entries of the columns table
        ([`granular_clock.md.geometry.column_table`][granular_clock.md.geometry.column_table]),
        skipping the segments the disc cannot meet; ``-1``, or a table of at most
        [`SHORT_TABLE`][granular_clock.md.box.SHORT_TABLE] segments, scans the whole table (same
        result).

    Returns
    -------
    (tau, code)
        Delay and wall code: ``walls.WALL_*``, or ``PARTITION_LEFT_FACE + 2 k``
        (segment ``k``'s face hit from the left) and ``PARTITION_RIGHT_FACE + 2 k``
        (from the right); ``(inf, -1)`` if none.
    """
    W = fp[P_W]
    H = fp[P_H]
    g = fp[P_G]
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
    if plate is not None:
        tau = plate_event(y - r, vy, g, plate[0], plate[1], t, best)
    else:
        tau = time_to_fall(max(y - r, 0.0), vy, g)
    if tau < best:
        best = tau
        code = WALL_FLOOR
    # ceiling
    tau = time_to_rise(max(H - r - y, 0.0), vy, g)
    if tau < best:
        best = tau
        code = WALL_CEILING
    # partition faces: linear in x, valid if the centre is between the segment's
    # ends at contact.  Segments are sorted by x, so the contact times grow along
    # the scan and it stops at the first one beyond the best so far.
    n = int(fp[P_NSEG])
    base = int(fp[P_SEG])
    first = 0
    end = n
    if cx >= 0 and n > SHORT_TABLE:
        col = int(fp[P_COLS]) + COLUMN_WIDTH * cx
        first = int(fp[col + COL_SEG_RIGHT])
        end = int(fp[col + COL_SEG_LEFT_END])
    if vx > 0.0:
        for k in range(first, n):
            xs = fp[base + 3 * k]
            if xs <= x:
                continue
            bottom = fp[base + 3 * k + 1]
            top = fp[base + 3 * k + 2]
            gap = xs - r - x
            if gap >= 0.0 or (y <= top and y >= bottom):
                tau = max(gap, 0.0) / vx
                if tau >= best:
                    break
                yc = y + vy * tau - 0.5 * g * tau * tau
                if yc <= top and yc >= bottom:
                    best = tau
                    code = PARTITION_LEFT_FACE + 2 * k
    elif vx < 0.0:
        for k in range(end - 1, -1, -1):
            xs = fp[base + 3 * k]
            if x < xs:
                continue
            bottom = fp[base + 3 * k + 1]
            top = fp[base + 3 * k + 2]
            gap = x - xs - r
            if gap >= 0.0 or (y <= top and y >= bottom):
                tau = max(gap, 0.0) / (-vx)
                if tau >= best:
                    break
                yc = y + vy * tau - 0.5 * g * tau * tau
                if yc <= top and yc >= bottom:
                    best = tau
                    code = PARTITION_RIGHT_FACE + 2 * k
    return best, code
