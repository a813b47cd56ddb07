"""The compiled event loop.

Plain ``@numba.njit(cache=True, _nrt=False)`` functions over the packed state of
:mod:`granular_clock.md.layout` (``fdisc``, ``idisc`` and a few small arrays).
The loop knows nothing of files, configs or plots.

``_nrt=False``: the event loop's kernels (here and in ``cells``, ``flight``,
``pair``, ``queue``, ``rng``, ``walls``) allocate nothing, so they are compiled
without numba's reference-counting runtime, and a call no longer increments and
decrements the count of every array it passes (atomic operations that took a
quarter of the loop's time in a profile: ``benchmarks/README.md``).  A kernel
that allocates (``observe``) keeps the runtime.

Event kinds (``ev_kind``) and the partner field (``ev_partner``):

=========  ============================  =====================================
kind       meaning                       partner
=========  ============================  =====================================
NONE (0)   nothing ahead                 -1
PAIR (1)   disc--disc contact            the other disc
WALL (2)   side wall, floor, ceiling,    a ``walls.WALL_*`` code, or a face's
           partition face                ``PARTITION_LEFT_FACE + 2 k`` (+1 seen
                                         from the right), ``k`` its segment
CORNER (3) a partition's end point       its index in the corners table
CROSS (4)  leaves its base cell          a ``cells.CROSS_*`` direction
=========  ============================  =====================================

Resting contacts.  Under gravity a disc pressed onto the partition's tip (or onto
an elastic floor) by its neighbours, or sliding over the tip, bounces ever faster
(a Zeno sequence).  The TC model counts those contacts, so the neighbours'
collisions that follow within ``t_c`` are elastic; as a backstop, a disc leaves
the tip or the elastic floor with a normal speed of at least ``v_min = sqrt(2 g
delta)`` (``delta = REST_GAP = 1e-9 sigma1``, set in
:mod:`granular_clock.md.simulation`): it then clears a gap ``delta`` before
gravity brings it back, which bounds the bounce rate, at a cost of at most
``m g delta`` of energy per such contact.

Crossings.  Every passage of a disc's centre over a compartment boundary
(``edges``, sorted: a centre at ``x`` is in compartment ``c`` = the number of
boundaries ``b <= x``, as :func:`observe` counts) is recorded at its exact time
``t0 + (b - x0) / v_x``, ``(x0, t0)`` the disc's stored flight.  It is found when
the flight is next brought forward (at the disc's next event of any kind), so
the record comes out of time order by at most a flight, and the crossings since
each disc's last event are still pending when a call returns (``pending_crossings``
in :mod:`granular_clock.md.crossings` finds them from the state).  The record:
``xt`` [M] the times, ``xd`` [M, 3] ``(disc, from, to)``, ``xn[0]`` the rows used;
a call returns 3 when fewer than ``2 len(edges)`` rows are left (``xn[1]`` the
events it processed), for the caller to drain the record and call again.

Counters (``counts``), in the order of :data:`EVENT_KINDS`: disc--disc
collisions, floor, other walls (sides, ceiling), partition faces, corner, cell
crossings, stale events, and disc--disc collisions made elastic by the TC model.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from granular_clock.md.box import SHORT_TABLE, box_wall_event
from granular_clock.md.branchless import opaque, select
from granular_clock.md.cells import (
    cell_insert,
    cell_remove,
    cross_step,
    crossing_event,
    level_cell,
    level_shape,
)
from granular_clock.md.flight import advance, position_at
from granular_clock.md.floor import plate_velocity
from granular_clock.md.geometry import (
    COL_CORNER_END,
    COL_CORNER_FIRST,
    COL_HI,
    COL_LO,
    COLUMN_WIDTH,
)
from granular_clock.md.layout import (
    COUNTER,
    CX,
    CY,
    EV_KIND,
    EV_PARTNER,
    EV_PCOUNT,
    EV_T,
    G_NX,
    G_NY,
    G_S,
    NXT,
    P_ALPHA,
    P_C0,
    P_COLS,
    P_CORNER,
    P_G,
    P_MASS,
    P_NCORNER,
    P_TC,
    P_TG,
    P_THERMAL,
    P_VMIN,
    PAIR_PARTNER,
    PAIR_PCOUNT,
    PAIR_T,
    RADIUS,
    SPECIES,
    T_LAST,
    T_LOCAL,
    VX,
    VY,
    WALL_CODE,
    WALL_T,
    X,
    Y,
)
from granular_clock.md.pair import pair_contact_time, pair_impulse
from granular_clock.md.prefetch import prefetch, prefetch_1d
from granular_clock.md.queue import tree_build, tree_runner_ups, tree_update
from granular_clock.md.rng import standard_normal, uniform_open
from granular_clock.md.walls import (
    PARTITION_LEFT_FACE,
    WALL_CEILING,
    WALL_FLOOR,
    WALL_LEFT,
    WALL_RIGHT,
    corner_event,
)

INF = math.inf

#: how far (in cells) a disc's centre is taken to stray from its base cell by
#: round-off when the corners it can meet are chosen (round-off is ~1e-14 of a cell)
CELL_MARGIN = 1e-6

NONE = 0
PAIR = 1
WALL = 2
CORNER = 3
CROSS = 4

EVENT_KINDS = ("pair", "floor", "wall", "partition", "corner", "cell", "stale", "tc_elastic")
C_PAIR, C_FLOOR, C_WALL, C_PARTITION, C_CORNER, C_CELL, C_STALE, C_TC = range(8)

#: From this many discs on (a state of 2 MB, a core's L2 cache), the loop prefetches
#: what the coming events will read: the rows of the next two event discs, the
#: bottom of the queue's climbs, the next event's partner or the cell heads its
#: crossing brings into reach (together +30-45 % at 60,000 discs, whose state is far
#: larger than the cache; the first of them alone was -3 % at 600, whose state fits
#: in it), and at a collision the partner's cells and climb (+8-10 %): see
#: ``benchmarks/README.md``.
PREFETCH_DISCS = 16384



@numba.njit(cache=True, _nrt=False, inline="always")
def _strip(cx, cy, dcx, dcy, k, nx, ny, row, off):
    """The cells of a base-resolution level (``row`` cells a row, from ``off``) that
    come into a reach of ``k`` cells when a disc steps by ``(dcx, dcy)`` (one of
    them 0) into base cell ``(cx, cy)``: the column (or row) ``k`` cells ahead,
    clipped to the grid, as ``(first cell, stride, count)``.  Chosen without jumps
    (the direction is a coin toss)."""
    horizontal = dcx != 0
    lx = select(horizontal, cx + dcx * k, max(cx - k, 0))
    ly = select(horizontal, max(cy - k, 0), cy + dcy * k)
    inside = (lx >= 0) & (lx < nx) & (ly >= 0) & (ly < ny)
    count = select(horizontal, min(cy + k, ny - 1) - ly, min(cx + k, nx - 1) - lx) + 1
    stride = select(horizontal, row, np.int64(1))
    return off + ly * row + lx, stride, select(inside, count, np.int64(0))


@numba.njit(cache=True, _nrt=False, inline="always")
def _block(cx, cy, k, m, nx, ny):
    """The level cells ``lx0..lx1``, ``ly0..ly1`` (a level of ``m`` base cells a
    cell) that cover the base cells within ``k`` of ``(cx, cy)``, clipped to the
    grid."""
    lx0 = max(cx - k, 0)
    lx1 = min(cx + k, nx - 1)
    ly0 = max(cy - k, 0)
    ly1 = min(cy + k, ny - 1)
    if m > 1:  # (an integer division costs tens of cycles: skip it at m = 1)
        lx0 //= m
        lx1 //= m
        ly0 //= m
        ly1 //= m
    return lx0, lx1, ly0, ly1


@numba.njit(cache=True, _nrt=False, inline="always")
def _gather(j, idd, scratch, n):
    """Append the discs of the cell list starting at ``j`` to ``scratch[n:]``;
    returns the new count.

    Most cells of a gas hold no disc or one, and which is a coin toss: the first
    member is taken without a jump, and the list walked only when there is more.
    """
    # (indices known to be >= 0 are cast to unsigned: numba then skips the
    # negative-index wrap-around, three instructions on each load's address)
    scratch[np.uint64(n)] = j
    n += np.int64(j >= 0)
    nxt = idd[np.uint64(select(j >= 0, j, np.int64(0))), NXT]
    if opaque(np.int64(j >= 0) & np.int64(nxt >= 0)) != 0:
        j = nxt
        while j >= 0:
            scratch[np.uint64(n)] = j
            n += 1
            j = idd[np.uint64(j), NXT]
    return n


@numba.njit(cache=True, _nrt=False, inline="always")
def _check(n, scratch, i, t, xi, yi, vxi, vyi, ri, g, fd, idd, pbest, ppartner, ppcount):
    """Disc ``i``'s earliest contact with the discs ``scratch[:n]`` (``i`` itself
    skipped), merged with the best so far."""
    for q in range(n):
        j = scratch[np.uint64(q)]
        if j != i:
            u = np.uint64(j)  # (>= 0: no wrap-around, see _gather)
            dt = t - fd[u, T_LOCAL]
            dx = xi - (fd[u, X] + fd[u, VX] * dt)
            dy = yi - (fd[u, Y] + fd[u, VY] * dt - 0.5 * g * dt * dt)
            dvx = vxi - fd[u, VX]
            dvy = vyi - (fd[u, VY] - g * dt)
            tau = pair_contact_time(dx, dy, dvx, dvy, ri + fd[u, RADIUS])
            if tau < pbest:
                pbest = tau
                ppartner = j
                ppcount = idd[u, COUNTER]
    return pbest, ppartner, ppcount


@numba.njit(cache=True, _nrt=False, inline="always")
def predict(i, t, old_cx, old_cy, fd, idd, heads, fp, grid, scratch, plate):
    """Find disc ``i``'s earliest event after time ``t`` (its flight must be at
    ``t``) and store it in its ``EV_*`` columns (the tree is not touched).

    The earliest disc--disc contact found is also kept (``PAIR_*``), and the
    earliest flat-wall contact (``WALL_*``).  With ``old_cx = -1`` everything is
    predicted afresh.  After a cell crossing (``old_cx, old_cy`` the cell left)
    the trajectory is unchanged: the wall contact stands, and while the
    remembered disc contact is still valid only the cells that came into reach
    are scanned (the predictions for the others are unchanged).
    """
    g = fp[P_G]
    xi = fd[i, X]
    yi = fd[i, Y]
    vxi = fd[i, VX]
    vyi = fd[i, VY]
    ri = fd[i, RADIUS]
    nx = grid[G_NX]
    ny = grid[G_NY]
    n_species = grid[G_S]
    cxi = idd[i, CX]
    cyi = idd[i, CY]
    # cell crossing
    best, sub = crossing_event(xi, yi, vxi, vyi, cxi, cyi, fp[P_C0], nx, ny, g)
    kind = CROSS if sub >= 0 else NONE
    partner = sub
    pcount = 0
    # flat walls: after a crossing the trajectory is unchanged, so is the contact
    if old_cx >= 0:
        tau = fd[i, WALL_T] - t
        code = idd[i, WALL_CODE]
    else:
        tau, code = box_wall_event(xi, yi, vxi, vyi, ri, t, fp, plate, cxi)
        fd[i, WALL_T] = t + tau
        idd[i, WALL_CODE] = code
    if tau < best:
        best = tau
        kind = WALL
        partner = code
    # the partitions' end points inside the box (the corners table).  With more
    # than SHORT_TABLE of them, only those of the column's range when the disc's
    # reach is inside the column's bounds (always, but for round-off:
    # geometry.column_table), so the work does not grow with the number of
    # corners; a short table (the paper's box: one corner) is scanned whole, as
    # cheap as the look-up
    base = int(fp[P_CORNER])
    k_first = 0
    k_end = int(fp[P_NCORNER])
    if k_end > SHORT_TABLE:
        col = int(fp[P_COLS]) + COLUMN_WIDTH * cxi
        reach = ri + (abs(vxi) * best if best < INF else INF)
        if xi - reach > fp[col + COL_LO] and xi + reach < fp[col + COL_HI]:
            k_first = int(fp[col + COL_CORNER_FIRST])
            k_end = int(fp[col + COL_CORNER_END])
    # Until ``best`` (no later than its crossing) the centre stays in its base cell's
    # row (or below it in the bottom row, over a plate below y = 0: corners are all
    # above y = 0), so only a corner within ``ri`` of the row can be met: the others
    # are skipped without a call (most corners of a windowed wall are far above or
    # below a disc near it)
    c0 = fp[P_C0]
    y_lo = cyi * c0 - ri - CELL_MARGIN * c0
    y_hi = (cyi + 1) * c0 + ri + CELL_MARGIN * c0
    for k in range(k_first, k_end):
        px = fp[base + 2 * k]
        py = fp[base + 2 * k + 1]
        if abs(xi - px) < ri + (abs(vxi) * best if best < INF else INF) and y_lo < py < y_hi:
            tau = corner_event(xi, yi, vxi, vyi, ri, px, py, g, best)
            if tau < best:
                best = tau
                kind = CORNER
                partner = k
    # other discs, level by level
    incremental = old_cx >= 0
    pbest = INF
    ppartner = -1
    ppcount = 0
    if incremental:
        j = idd[i, PAIR_PARTNER]
        if j >= 0 and idd[j, COUNTER] != idd[i, PAIR_PCOUNT]:
            incremental = False  # the remembered contact is stale: scan everything
        else:
            pbest = fd[i, PAIR_T] - t
            ppartner = j
            ppcount = idd[i, PAIR_PCOUNT]
    s = idd[i, SPECIES]
    # after a crossing: the direction moved, one of them 0 (for the strips below)
    dcx = cxi - old_cx
    dcy = cyi - old_cy
    for u in range(n_species):
        m, row, off, k = level_shape(grid, s, u)
        # Only levels at base resolution are scanned incrementally: there "in reach"
        # is the same relation seen from either disc, so a disc that comes into
        # reach is always scanned by the one that moved.  A coarse level cell may
        # have been scanned before a disc entered it without that disc having
        # scanned us, so coarse levels are scanned whole.
        if incremental and m == 1:
            # one step across a cell edge brings exactly one strip of cells into reach
            c, stride, count = _strip(cxi, cyi, dcx, dcy, k, nx, ny, row, off)
            n = 0
            for _ in range(count):
                n = _gather(heads[np.uint64(c)], idd, scratch, n)
                c += stride
            pbest, ppartner, ppcount = _check(
                n, scratch, i, t, xi, yi, vxi, vyi, ri, g, fd, idd, pbest, ppartner, ppcount)
            continue
        lx0, lx1, ly0, ly1 = _block(cxi, cyi, k, m, nx, ny)
        n = 0
        for ly in range(ly0, ly1 + 1):
            for lx in range(lx0, lx1 + 1):
                n = _gather(heads[np.uint64(off + ly * row + lx)], idd, scratch, n)
        pbest, ppartner, ppcount = _check(
            n, scratch, i, t, xi, yi, vxi, vyi, ri, g, fd, idd, pbest, ppartner, ppcount)
    fd[i, PAIR_T] = t + pbest
    idd[i, PAIR_PARTNER] = ppartner
    idd[i, PAIR_PCOUNT] = ppcount
    if pbest < best:
        best = pbest
        kind = PAIR
        partner = ppartner
        pcount = ppcount
    fd[i, EV_T] = t + best if kind != NONE else INF
    idd[i, EV_KIND] = kind
    idd[i, EV_PARTNER] = partner
    idd[i, EV_PCOUNT] = pcount


@numba.njit(cache=True, _nrt=False)
def plate_bounce(vy, u, e, v_min):
    """Vertical velocity of a disc leaving the vibrating plate (velocity ``u``):
    ``v' - u = -e (v - u)``, and at least ``v_min`` faster than the plate (a disc
    resting or chattering on it then clears a gap before the plate catches it up
    again: see docs/geometry.md)."""
    rel = vy - u
    out = -e * rel if rel < 0.0 else rel
    return u + max(out, v_min)


@numba.njit(cache=True, _nrt=False)
def thermal_floor_velocity(rng, temperature, mass):
    """Velocity of a disc leaving a thermal wall at ``temperature``.

    ``v_x = sqrt(T/m) N(0,1)`` and the flux-weighted (Rayleigh) normal component
    ``v_y = sqrt(-2 (T/m) ln U)``, ``U`` uniform on (0, 1).
    """
    scale = math.sqrt(temperature / mass)
    vxn = scale * standard_normal(rng)
    vyn = scale * math.sqrt(-2.0 * math.log(uniform_open(rng)))
    return vxn, vyn


@numba.njit(cache=True, _nrt=False, inline="always")
def _prefetch_event(q, fd, idd, heads, grid):
    """Prefetch what disc ``q``'s pending event will read: its partner's row (a
    disc--disc contact) and the heads of the cells a crossing brings into reach
    (for another event, of the disc's own row of cells, the middle of the block a
    disc--disc contact rescans)."""
    kind = idd[q, EV_KIND]
    partner = idd[q, EV_PARTNER]
    j = select(kind == PAIR, partner, q)
    prefetch(fd, j, 0)
    prefetch(fd, j, 8)
    dcx, dcy = cross_step(partner)
    cross = np.int64(kind == CROSS)
    dcx *= cross
    dcy *= cross
    cx = idd[q, CX] + dcx
    cy = idd[q, CY] + dcy
    s = idd[q, SPECIES]
    for u in range(grid[G_S]):
        m, row, off, k = level_shape(grid, s, u)
        if m != 1:
            continue
        c, stride, count = _strip(cx, cy, dcx, dcy, k, grid[G_NX], grid[G_NY], row, off)
        for _ in range(count):
            prefetch_1d(heads, c)
            c += stride


@numba.njit(cache=True, _nrt=False, inline="always")
def _prefetch_climb(tree_t, node):
    """Prefetch the bottom three levels of the queue's climb from leaf ``node``
    (above them the tree stays in cache)."""
    for _ in range(3):
        prefetch_1d(tree_t, node)
        node = (node + 2) >> 2


@numba.njit(cache=True, _nrt=False, inline="always")
def _prefetch_deferred(q, fd, idd, heads, grid):
    """:func:`_prefetch_event` of disc ``q`` if ``q >= 0`` (one put off to the end
    of an event); returns -1, nothing left to do."""
    if q >= 0:
        _prefetch_event(q, fd, idd, heads, grid)
    return -1


@numba.njit(cache=True, _nrt=False, inline="always")
def _prefetch_block(q, fd, idd, heads, grid):
    """Prefetch the rows of the first members of the cells that a full scan of disc
    ``q`` reads (for the partner of a collision: its scan comes after the other
    disc's, so the rows have that long to arrive)."""
    cx = idd[q, CX]
    cy = idd[q, CY]
    s = idd[q, SPECIES]
    for u in range(grid[G_S]):
        m, row, off, k = level_shape(grid, s, u)
        lx0, lx1, ly0, ly1 = _block(cx, cy, k, m, grid[G_NX], grid[G_NY])
        for ly in range(ly0, ly1 + 1):
            for lx in range(lx0, lx1 + 1):
                h = heads[np.uint64(off + ly * row + lx)]
                prefetch(fd, select(h >= 0, h, q), 0)


@numba.njit(cache=True, _nrt=False, inline="always")
def _fly(fd, i, t, g, edges, xt, xd, xn):
    """:func:`advance` disc ``i`` to ``t``, recording the compartment boundaries its
    centre crossed on the way (see the module doc; a disc crosses one only now and
    then, and the test is two comparisons a boundary)."""
    x0 = fd[i, X]
    t0 = fd[i, T_LOCAL]
    advance(fd, i, t, g)
    x1 = fd[i, X]
    for e in range(edges.shape[0]):
        b = edges[e]
        if (x0 >= b) != (x1 >= b):
            _record_crossing(i, t0 + (b - x0) / fd[i, VX], x1 > x0, e, xt, xd, xn)


@numba.njit(cache=True, _nrt=False)
def _record_crossing(i, tc, rightwards, e, xt, xd, xn):
    """One row of the crossing record: disc ``i`` went over boundary ``e`` at time
    ``tc``, to the right (compartment ``e`` to ``e + 1``) or to the left."""
    n = xn[0]
    xt[n] = tc
    xd[n, 0] = i
    right = np.int64(rightwards)
    xd[n, 1] = e + 1 - right
    xd[n, 2] = e + right
    xn[0] = n + 1


@numba.njit(cache=True, _nrt=False)
def run_events(
    t_stop, max_pairs, max_events, fd, idd, heads, tree, tree_t, rng, counts, clock, fp, grid,
    scratch, edges, xt, xd, xn, plate=None,
):
    """Process events in time order until the next one lies beyond ``t_stop``,
    ``counts[C_PAIR]`` reaches ``max_pairs`` or ``max_events`` events (of every
    kind, stale predictions included) have been processed in this call.

    Stopping changes no disc state (flights are lazy), so where a run is cut into
    calls does not change its trajectory.  Returns 0 when stopped by time (the
    clock is then ``t_stop``), 1 when stopped by the collision budget, 2 when
    stopped by the event budget (the clock is then the last event's time): the
    caller's bound on the wall time of one call, whatever the events are (a
    floor-bound bed at ``gamma = 1e-30`` makes almost no collisions), and 3 when
    the crossing record (``xt``, ``xd``, ``xn``: see the module doc) is nearly
    full, ``xn[1]`` then the number of events processed.
    """
    g = fp[P_G]
    alpha = fp[P_ALPHA]
    t_c = fp[P_TC]
    thermal = fp[P_THERMAL] > 0.0
    T_G = fp[P_TG]
    v_min = fp[P_VMIN]
    corners = int(fp[P_CORNER])
    far = fd.shape[0] >= PREFETCH_DISCS
    asked = -1
    deferred = -1
    tree_base = (tree.shape[0] + 2) // 4
    left = max_events
    # (an event records at most two discs' crossings of every boundary)
    x_room = xt.shape[0] - 2 * edges.shape[0]
    while True:
        if counts[C_PAIR] >= max_pairs:
            return 1
        if left <= 0:
            return 2
        if xn[0] > x_room:
            xn[1] = max_events - left
            return 3
        left -= 1
        i = tree[1]
        t = tree_t[1]
        if t > t_stop:
            clock[0] = t_stop
            return 0
        clock[0] = t
        if far:
            # A large state does not fit in cache and the coming events' discs are
            # anywhere: guess them from the top of the queue (the next event is almost
            # always the runner-up's, r) and start loading the row of the one after
            # (r2), whose own event then finds it in cache
            r, r2 = tree_runner_ups(tree, tree_t, 3)
            prefetch(fd, r2, 0)
            prefetch(fd, r2, 8)
            # and the bottom of the climbs that will follow this event (i's) and the
            # next one (r's)
            _prefetch_climb(tree_t, tree_base + i)
            _prefetch_climb(tree_t, tree_base + r)
            # If the next disc's row was asked for one event ago (as r2, right three
            # times in four), start loading what its event will read, the partner's
            # row or the cells coming into reach.  Otherwise reading the row now would
            # wait for it: ask for it, and do the rest once this event is done (the
            # new event the disc here gets is often the one after next, which the
            # tree cannot show yet; +6 % at 60,000 discs, 10 of 12 paired rounds)
            q = select(r >= 0, r, i)
            if q == asked:
                _prefetch_event(q, fd, idd, heads, grid)
            else:
                prefetch(fd, q, 0)
                prefetch(fd, q, 8)
                deferred = q
            asked = r2
        kind = idd[i, EV_KIND]
        if kind == PAIR:
            j = idd[i, EV_PARTNER]
            if idd[j, COUNTER] != idd[i, EV_PCOUNT]:
                counts[C_STALE] += 1
                _fly(fd, i, t, g, edges, xt, xd, xn)
                predict(i, t, -1, -1, fd, idd, heads, fp, grid, scratch, plate)
                tree_update(tree, tree_t, i, fd[i, EV_T])
                deferred = _prefetch_deferred(deferred, fd, idd, heads, grid)
                continue
            if far:
                # j rescans its whole block after i: start loading its cells' first
                # members now (+5 % at 60,000 discs; doing the same for i, whose scan
                # comes at once, changes nothing), and the bottom of its climb (+3-5 %)
                _prefetch_block(j, fd, idd, heads, grid)
                _prefetch_climb(tree_t, tree_base + j)
            _fly(fd, i, t, g, edges, xt, xd, xn)
            _fly(fd, j, t, g, edges, xt, xd, xn)
            dx = fd[i, X] - fd[j, X]
            dy = fd[i, Y] - fd[j, Y]
            dist = math.sqrt(dx * dx + dy * dy)
            ex = dx / dist
            ey = dy / dist
            # TC model: elastic if either disc had a contact less than t_c ago
            restitution = alpha
            if t - fd[i, T_LAST] < t_c or t - fd[j, T_LAST] < t_c:
                restitution = 1.0
                if alpha < 1.0:
                    counts[C_TC] += 1
            vn = (fd[i, VX] - fd[j, VX]) * ex + (fd[i, VY] - fd[j, VY]) * ey
            if vn < 0.0:
                mi = fp[P_MASS + idd[i, SPECIES]]
                mj = fp[P_MASS + idd[j, SPECIES]]
                ji, jj = pair_impulse(vn, mi, mj, restitution)
                fd[i, VX] -= ji * ex
                fd[i, VY] -= ji * ey
                fd[j, VX] += jj * ex
                fd[j, VY] += jj * ey
            fd[i, T_LAST] = t
            fd[j, T_LAST] = t
            idd[i, COUNTER] += 1
            idd[j, COUNTER] += 1
            counts[C_PAIR] += 1
            predict(i, t, -1, -1, fd, idd, heads, fp, grid, scratch, plate)
            tree_update(tree, tree_t, i, fd[i, EV_T])
            predict(j, t, -1, -1, fd, idd, heads, fp, grid, scratch, plate)
            tree_update(tree, tree_t, j, fd[j, EV_T])
            deferred = _prefetch_deferred(deferred, fd, idd, heads, grid)
            continue
        _fly(fd, i, t, g, edges, xt, xd, xn)
        old_cx = -1
        old_cy = -1
        if kind == WALL or kind == CORNER:
            # the TC model counts every contact: a disc squeezed between the tip (or a
            # wall) and its neighbours then collides elastically with them, instead of
            # collapsing onto the fixed point in ever faster bounces
            fd[i, T_LAST] = t
        if kind == WALL:
            code = idd[i, EV_PARTNER]
            if code == WALL_FLOOR:
                counts[C_FLOOR] += 1
                if thermal:
                    fd[i, VX], fd[i, VY] = thermal_floor_velocity(
                        rng, T_G, fp[P_MASS + idd[i, SPECIES]])
                elif plate is not None:
                    fd[i, VY] = plate_bounce(fd[i, VY], plate_velocity(plate[0], plate[1], t),
                                             plate[2], v_min)
                else:
                    fd[i, VY] = max(abs(fd[i, VY]), v_min)
            elif code == WALL_LEFT:
                counts[C_WALL] += 1
                fd[i, VX] = abs(fd[i, VX])
            elif code == WALL_RIGHT:
                counts[C_WALL] += 1
                fd[i, VX] = -abs(fd[i, VX])
            elif code == WALL_CEILING:
                counts[C_WALL] += 1
                fd[i, VY] = -abs(fd[i, VY])
            elif (code - PARTITION_LEFT_FACE) & 1 == 0:
                # segment (code - 4) // 2, seen from the left
                counts[C_PARTITION] += 1
                fd[i, VX] = -abs(fd[i, VX])
            else:
                counts[C_PARTITION] += 1
                fd[i, VX] = abs(fd[i, VX])
            idd[i, COUNTER] += 1
        elif kind == CORNER:
            counts[C_CORNER] += 1
            # (the corner's index; an engine before the corners table stored -1
            # for its one corner)
            k = corners + 2 * max(idd[i, EV_PARTNER], 0)
            nxv = fd[i, X] - fp[k]
            nyv = fd[i, Y] - fp[k + 1]
            norm = math.sqrt(nxv * nxv + nyv * nyv)
            nxv /= norm
            nyv /= norm
            vn = fd[i, VX] * nxv + fd[i, VY] * nyv
            if vn < 0.0:
                fd[i, VX] -= 2.0 * vn * nxv
                fd[i, VY] -= 2.0 * vn * nyv
                vn = -vn
            if vn < v_min:
                # a disc sliding over the tip, or resting on it under its neighbours,
                # would bounce ever faster: leave with at least v_min (see module doc)
                fd[i, VX] += (v_min - vn) * nxv
                fd[i, VY] += (v_min - vn) * nyv
            idd[i, COUNTER] += 1
        elif kind == CROSS:
            counts[C_CELL] += 1
            s = idd[i, SPECIES]
            old_cx = idd[i, CX]
            old_cy = idd[i, CY]
            old = level_cell(old_cx, old_cy, s, grid)
            dcx, dcy = cross_step(idd[i, EV_PARTNER])
            idd[i, CX] += dcx
            idd[i, CY] += dcy
            new = level_cell(idd[i, CX], idd[i, CY], s, grid)
            if new != old:
                cell_remove(i, old, heads, idd)
                cell_insert(i, new, heads, idd)
        predict(i, t, old_cx, old_cy, fd, idd, heads, fp, grid, scratch, plate)
        tree_update(tree, tree_t, i, fd[i, EV_T])
        deferred = _prefetch_deferred(deferred, fd, idd, heads, grid)


@numba.njit(cache=True, _nrt=False)
def initialise(t, fd, idd, heads, tree, tree_t, fp, grid, scratch, plate=None):
    """Sort discs into cells, predict every disc's first event, build the tree.

    All discs must be synchronised at time ``t`` (``T_LOCAL == t``).
    """
    c0 = fp[P_C0]
    nx = grid[G_NX]
    ny = grid[G_NY]
    heads[:] = -1
    for i in range(fd.shape[0]):
        cx = min(max(int(math.floor(fd[i, X] / c0)), 0), nx - 1)
        cy = min(max(int(math.floor(fd[i, Y] / c0)), 0), ny - 1)
        idd[i, CX] = cx
        idd[i, CY] = cy
        cell_insert(i, level_cell(cx, cy, idd[i, SPECIES], grid), heads, idd)
    for i in range(fd.shape[0]):
        predict(i, t, -1, -1, fd, idd, heads, fp, grid, scratch, plate)
    tree_build(tree, tree_t, fd[:, EV_T])


@numba.njit(cache=True)
def observe(t, fd, idd, n_species, edges, g, species_mass, occupancy, temperature,
            compartment_temperature, mean_height):
    """Observables at time ``t`` (state not modified), written into the outputs.

    ``edges`` [K - 1]: the compartments' boundaries, sorted; a disc is in
    compartment ``c`` = the number of boundaries ``b <= x`` (``x`` its centre).
    ``occupancy[s, c]``: fraction of species ``s`` in compartment ``c``;
    ``temperature[s]``: ``<m |v|^2> / 2`` (2D kinetic temperature), and
    ``compartment_temperature[s, c]`` the same over the discs of ``s`` in ``c``;
    ``mean_height[s, c]``: mean centre height of ``s`` in ``c``; NaN where
    compartment ``c`` holds none of ``s``.
    """
    n_comp = edges.shape[0] + 1
    count = np.zeros(n_species)
    energy = np.zeros(n_species)
    per = np.zeros((n_species, n_comp))
    height = np.zeros((n_species, n_comp))
    energy_c = np.zeros((n_species, n_comp))
    for i in range(fd.shape[0]):
        xi, yi, vxi, vyi = position_at(fd, i, t, g)
        s = idd[i, SPECIES]
        e = 0.5 * species_mass[s] * (vxi * vxi + vyi * vyi)
        count[s] += 1.0
        energy[s] += e
        c = 0
        while c < n_comp - 1 and xi >= edges[c]:
            c += 1
        per[s, c] += 1.0
        height[s, c] += yi
        energy_c[s, c] += e
    for s in range(n_species):
        temperature[s] = energy[s] / count[s]
        for c in range(n_comp):
            occupancy[s, c] = per[s, c] / count[s]
            if per[s, c] > 0:
                mean_height[s, c] = height[s, c] / per[s, c]
                compartment_temperature[s, c] = energy_c[s, c] / per[s, c]
            else:
                mean_height[s, c] = np.nan
                compartment_temperature[s, c] = np.nan


@numba.njit(cache=True, _nrt=False)
def positions_at(t, fd, g, out):
    """All discs' ``(x, y, vx, vy)`` at time ``t`` into ``out`` [N, 4]."""
    for i in range(fd.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = position_at(fd, i, t, g)
