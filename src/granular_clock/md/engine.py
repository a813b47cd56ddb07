"""The compiled event loop.

Plain ``@numba.njit(cache=True)`` functions over the struct-of-arrays state of
:mod:`granular_clock.md.state`.  The loop knows nothing of files, configs or plots.

Event kinds (``ev_kind``) and the partner field (``ev_partner``):

=========  ============================  =====================================
kind       meaning                       partner
=========  ============================  =====================================
NONE (0)   nothing ahead                 -1
PAIR (1)   disc--disc contact            the other disc
WALL (2)   side wall, floor, ceiling,    a ``walls.WALL_*`` / ``PARTITION_*``
           partition face                code
CORNER (3) the partition's top point     -1
CROSS (4)  leaves its base cell          a ``cells.CROSS_*`` direction
=========  ============================  =====================================

Counters (``counts``), in the order of :data:`EVENT_KINDS`: disc--disc
collisions, floor, other walls (sides, ceiling), partition faces, corner, cell
crossings, stale events, and disc--disc collisions made elastic by the TC model.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from granular_clock.md.cells import (
    CROSS_DOWN,
    CROSS_LEFT,
    CROSS_RIGHT,
    CROSS_UP,
    cell_insert,
    cell_remove,
    crossing_event,
    level_cell,
)
from granular_clock.md.flight import advance, position_at
from granular_clock.md.pair import collide_pair, pair_contact_time
from granular_clock.md.queue import tree_build, tree_update
from granular_clock.md.rng import standard_normal, uniform_open
from granular_clock.md.walls import (
    PARTITION_LEFT_FACE,
    PARTITION_RIGHT_FACE,
    WALL_CEILING,
    WALL_FLOOR,
    WALL_LEFT,
    WALL_RIGHT,
    corner_event,
    flat_wall_event,
)

INF = math.inf

NONE = 0
PAIR = 1
WALL = 2
CORNER = 3
CROSS = 4

EVENT_KINDS = ("pair", "floor", "wall", "partition", "corner", "cell", "stale", "tc_elastic")
C_PAIR, C_FLOOR, C_WALL, C_PARTITION, C_CORNER, C_CELL, C_STALE, C_TC = range(8)

# indices into the float parameter vector ``fp``
P_W, P_H, P_WALL_H, P_G, P_TG, P_ALPHA, P_TC, P_C0, P_THERMAL = range(9)
N_FLOAT_PARAMS = 9


@numba.njit(cache=True)
def predict(
    i, t, old_cx, old_cy, x, y, vx, vy, t_local, radius, species, counter, cx, cy, nxt,
    heads, ev_t, ev_kind, ev_partner, ev_pcount, pair_t, pair_partner, pair_pcount,
    fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k,
):
    """Find disc ``i``'s earliest event after time ``t`` (its state must be at ``t``)
    and store it in the ``ev_*`` arrays (the tree is not touched).

    The earliest disc--disc contact found is also kept in ``pair_*``.  With
    ``old_cx = -1`` every neighbour cell is scanned.  After a cell crossing
    (``old_cx, old_cy`` the cell left), while the remembered contact is still
    valid, only the cells that came into reach are scanned: the predictions for
    the others are unchanged, since neither trajectory changed.
    """
    W = fp[P_W]
    g = fp[P_G]
    wall_h = fp[P_WALL_H]
    xi = x[i]
    yi = y[i]
    vxi = vx[i]
    vyi = vy[i]
    ri = radius[i]
    nx = grid_n[0]
    ny = grid_n[1]
    # cell crossing
    best, sub = crossing_event(xi, yi, vxi, vyi, cx[i], cy[i], fp[P_C0], nx, ny, g)
    kind = CROSS if sub >= 0 else NONE
    partner = sub
    pcount = 0
    # flat walls
    tau, code = flat_wall_event(xi, yi, vxi, vyi, ri, W, fp[P_H], wall_h, g)
    if tau < best:
        best = tau
        kind = WALL
        partner = code
    # the partition's top end point
    if wall_h > 0.0 and abs(xi - 0.5 * W) < ri + (abs(vxi) * best if best < INF else INF):
        tau = corner_event(xi, yi, vxi, vyi, ri, 0.5 * W, wall_h, g, best)
        if tau < best:
            best = tau
            kind = CORNER
            partner = -1
    # other discs, level by level
    incremental = old_cx >= 0
    pbest = INF
    ppartner = -1
    ppcount = 0
    if incremental:
        j = pair_partner[i]
        if j >= 0 and counter[j] != pair_pcount[i]:
            incremental = False  # the remembered contact is stale: scan everything
        else:
            pbest = pair_t[i] - t
            ppartner = j
            ppcount = pair_pcount[i]
    s = species[i]
    cxi = cx[i]
    cyi = cy[i]
    for u in range(level_mult.shape[0]):
        k = reach_k[s, u]
        m = level_mult[u]
        lx0 = max(cxi - k, 0) // m
        lx1 = min(cxi + k, nx - 1) // m
        ly0 = max(cyi - k, 0) // m
        ly1 = min(cyi + k, ny - 1) // m
        # Only levels at base resolution are scanned incrementally: there "in reach"
        # is the same relation seen from either disc, so a disc that comes into
        # reach is always scanned by the one that moved.  A coarse level cell may
        # have been scanned before a disc entered it without that disc having
        # scanned us, so coarse levels are scanned whole.
        partial = incremental and m == 1
        ox0 = ox1 = oy0 = oy1 = 0
        if partial:
            ox0 = max(old_cx - k, 0)
            ox1 = min(old_cx + k, nx - 1)
            oy0 = max(old_cy - k, 0)
            oy1 = min(old_cy + k, ny - 1)
        row = level_nx[u]
        off = level_off[u]
        for part in range(4 if partial else 1):
            # the new block, or after a crossing its parts outside the old block:
            # columns left/right of it (all rows), then rows below/above it
            bx0 = lx0
            bx1 = lx1
            by0 = ly0
            by1 = ly1
            if partial:
                if part == 0:
                    bx1 = min(lx1, ox0 - 1)
                elif part == 1:
                    bx0 = max(lx0, ox1 + 1)
                else:
                    bx0 = max(lx0, ox0)
                    bx1 = min(lx1, ox1)
                    if part == 2:
                        by1 = min(ly1, oy0 - 1)
                    else:
                        by0 = max(ly0, oy1 + 1)
            for ly in range(by0, by1 + 1):
                for lx in range(bx0, bx1 + 1):
                    j = heads[off + ly * row + lx]
                    while j >= 0:
                        if j != i:
                            dt = t - t_local[j]
                            dx = xi - (x[j] + vx[j] * dt)
                            dy = yi - (y[j] + vy[j] * dt - 0.5 * g * dt * dt)
                            dvx = vxi - vx[j]
                            dvy = vyi - (vy[j] - g * dt)
                            tau = pair_contact_time(dx, dy, dvx, dvy, ri + radius[j])
                            if tau < pbest:
                                pbest = tau
                                ppartner = j
                                ppcount = counter[j]
                        j = nxt[j]
    pair_t[i] = t + pbest
    pair_partner[i] = ppartner
    pair_pcount[i] = ppcount
    if pbest < best:
        best = pbest
        kind = PAIR
        partner = ppartner
        pcount = ppcount
    ev_t[i] = t + best if kind != NONE else INF
    ev_kind[i] = kind
    ev_partner[i] = partner
    ev_pcount[i] = pcount


@numba.njit(cache=True)
def thermal_floor_velocity(rng, temperature, mass):
    """Velocity of a disc leaving a thermal wall at ``temperature``.

    ``v_x = sqrt(T/m) N(0,1)`` and the flux-weighted (Rayleigh) normal component
    ``v_y = sqrt(-2 (T/m) ln U)``, ``U`` uniform on (0, 1).
    """
    scale = math.sqrt(temperature / mass)
    vxn = scale * standard_normal(rng)
    vyn = scale * math.sqrt(-2.0 * math.log(uniform_open(rng)))
    return vxn, vyn


@numba.njit(cache=True)
def run_events(
    t_stop, max_pairs,
    x, y, vx, vy, t_local, t_last, radius, mass, species, counter,
    cx, cy, nxt, prv, heads,
    ev_t, ev_kind, ev_partner, ev_pcount, pair_t, pair_partner, pair_pcount, tree,
    rng, counts, clock,
    fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k,
):
    """Process events in time order until the next one lies beyond ``t_stop`` or
    ``counts[C_PAIR]`` reaches ``max_pairs``.

    Stopping changes no disc state (flights are lazy), so where a run is cut into
    calls does not change its trajectory.  Returns 0 when stopped by time (the
    clock is then ``t_stop``), 1 when stopped by the collision budget.
    """
    W = fp[P_W]
    g = fp[P_G]
    wall_h = fp[P_WALL_H]
    alpha = fp[P_ALPHA]
    t_c = fp[P_TC]
    thermal = fp[P_THERMAL] > 0.0
    T_G = fp[P_TG]
    while True:
        if counts[C_PAIR] >= max_pairs:
            return 1
        i = tree[1]
        t = ev_t[i]
        if t > t_stop:
            clock[0] = t_stop
            return 0
        clock[0] = t
        kind = ev_kind[i]
        if kind == PAIR:
            j = ev_partner[i]
            if counter[j] != ev_pcount[i]:
                counts[C_STALE] += 1
                advance(x, y, vx, vy, t_local, i, t, g)
                predict(i, t, -1, -1, x, y, vx, vy, t_local, radius, species, counter, cx, cy,
                        nxt, heads, ev_t, ev_kind, ev_partner, ev_pcount,
                        pair_t, pair_partner, pair_pcount,
                        fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k)
                tree_update(tree, ev_t, i)
                continue
            advance(x, y, vx, vy, t_local, i, t, g)
            advance(x, y, vx, vy, t_local, j, t, g)
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            dist = math.sqrt(dx * dx + dy * dy)
            ex = dx / dist
            ey = dy / dist
            # TC model: elastic if either disc collided less than t_c ago
            restitution = alpha
            if t - t_last[i] < t_c or t - t_last[j] < t_c:
                restitution = 1.0
                if alpha < 1.0:
                    counts[C_TC] += 1
            collide_pair(vx, vy, mass, i, j, ex, ey, restitution)
            t_last[i] = t
            t_last[j] = t
            counter[i] += 1
            counter[j] += 1
            counts[C_PAIR] += 1
            predict(i, t, -1, -1, x, y, vx, vy, t_local, radius, species, counter, cx, cy,
                    nxt, heads, ev_t, ev_kind, ev_partner, ev_pcount,
                    pair_t, pair_partner, pair_pcount,
                    fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k)
            tree_update(tree, ev_t, i)
            predict(j, t, -1, -1, x, y, vx, vy, t_local, radius, species, counter, cx, cy,
                    nxt, heads, ev_t, ev_kind, ev_partner, ev_pcount,
                    pair_t, pair_partner, pair_pcount,
                    fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k)
            tree_update(tree, ev_t, j)
            continue
        advance(x, y, vx, vy, t_local, i, t, g)
        old_cx = -1
        old_cy = -1
        if kind == WALL:
            code = ev_partner[i]
            if code == WALL_FLOOR:
                counts[C_FLOOR] += 1
                if thermal:
                    vx[i], vy[i] = thermal_floor_velocity(rng, T_G, mass[i])
                else:
                    vy[i] = abs(vy[i])
            elif code == WALL_LEFT:
                counts[C_WALL] += 1
                vx[i] = abs(vx[i])
            elif code == WALL_RIGHT:
                counts[C_WALL] += 1
                vx[i] = -abs(vx[i])
            elif code == WALL_CEILING:
                counts[C_WALL] += 1
                vy[i] = -abs(vy[i])
            elif code == PARTITION_LEFT_FACE:
                counts[C_PARTITION] += 1
                vx[i] = -abs(vx[i])
            elif code == PARTITION_RIGHT_FACE:
                counts[C_PARTITION] += 1
                vx[i] = abs(vx[i])
            counter[i] += 1
        elif kind == CORNER:
            counts[C_CORNER] += 1
            nxv = x[i] - 0.5 * W
            nyv = y[i] - wall_h
            norm = math.sqrt(nxv * nxv + nyv * nyv)
            nxv /= norm
            nyv /= norm
            vn = vx[i] * nxv + vy[i] * nyv
            if vn < 0.0:
                vx[i] -= 2.0 * vn * nxv
                vy[i] -= 2.0 * vn * nyv
            counter[i] += 1
        elif kind == CROSS:
            counts[C_CELL] += 1
            s = species[i]
            old = level_cell(cx[i], cy[i], s, level_mult, level_nx, level_off)
            direction = ev_partner[i]
            old_cx = cx[i]
            old_cy = cy[i]
            if direction == CROSS_RIGHT:
                cx[i] += 1
            elif direction == CROSS_LEFT:
                cx[i] -= 1
            elif direction == CROSS_UP:
                cy[i] += 1
            elif direction == CROSS_DOWN:
                cy[i] -= 1
            new = level_cell(cx[i], cy[i], s, level_mult, level_nx, level_off)
            if new != old:
                cell_remove(i, old, heads, nxt, prv)
                cell_insert(i, new, heads, nxt, prv)
        predict(i, t, old_cx, old_cy, x, y, vx, vy, t_local, radius, species, counter, cx,
                cy, nxt, heads, ev_t, ev_kind, ev_partner, ev_pcount,
                pair_t, pair_partner, pair_pcount,
                fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k)
        tree_update(tree, ev_t, i)


@numba.njit(cache=True)
def initialise(
    t, x, y, vx, vy, t_local, radius, species, counter, cx, cy, nxt, prv, heads,
    ev_t, ev_kind, ev_partner, ev_pcount, pair_t, pair_partner, pair_pcount, tree,
    fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k,
):
    """Sort discs into cells, predict every disc's first event, build the tree.

    All discs must be synchronised at time ``t`` (``t_local == t``).
    """
    c0 = fp[P_C0]
    nx = grid_n[0]
    ny = grid_n[1]
    heads[:] = -1
    for i in range(x.shape[0]):
        cx[i] = min(max(int(math.floor(x[i] / c0)), 0), nx - 1)
        cy[i] = min(max(int(math.floor(y[i] / c0)), 0), ny - 1)
        cell_insert(i, level_cell(cx[i], cy[i], species[i], level_mult, level_nx, level_off),
                    heads, nxt, prv)
    for i in range(x.shape[0]):
        predict(i, t, -1, -1, x, y, vx, vy, t_local, radius, species, counter, cx,
                cy, nxt, heads, ev_t, ev_kind, ev_partner, ev_pcount,
                pair_t, pair_partner, pair_pcount,
                fp, grid_n, level_mult, level_nx, level_ny, level_off, reach_k)
    tree_build(tree, ev_t)


@numba.njit(cache=True)
def observe(t, x, y, vx, vy, t_local, mass, species, n_species, half, g,
            n_left, temperature, mean_height):
    """Observables at time ``t`` (state not modified), written into the outputs.

    ``n_left[s]``: fraction of species ``s`` with centre at ``x < W/2``;
    ``temperature[s]``: ``<m |v|^2> / 2`` (2D kinetic temperature);
    ``mean_height[s, side]``: mean centre height in box L (0) and R (1), NaN if
    the box holds none of ``s``.
    """
    count = np.zeros(n_species)
    left = np.zeros(n_species)
    energy = np.zeros(n_species)
    height = np.zeros((n_species, 2))
    per_side = np.zeros((n_species, 2))
    for i in range(x.shape[0]):
        xi, yi, vxi, vyi = position_at(x, y, vx, vy, t_local, i, t, g)
        s = species[i]
        count[s] += 1.0
        energy[s] += 0.5 * mass[i] * (vxi * vxi + vyi * vyi)
        side = 0 if xi < half else 1
        if side == 0:
            left[s] += 1.0
        height[s, side] += yi
        per_side[s, side] += 1.0
    for s in range(n_species):
        n_left[s] = left[s] / count[s]
        temperature[s] = energy[s] / count[s]
        for side in range(2):
            mean_height[s, side] = (
                height[s, side] / per_side[s, side] if per_side[s, side] > 0 else np.nan
            )


@numba.njit(cache=True)
def positions_at(t, x, y, vx, vy, t_local, g, out_x, out_y, out_vx, out_vy):
    """All discs' positions and velocities at time ``t`` into the ``out_*`` arrays."""
    for i in range(x.shape[0]):
        out_x[i], out_y[i], out_vx[i], out_vy[i] = position_at(x, y, vx, vy, t_local, i, t, g)
