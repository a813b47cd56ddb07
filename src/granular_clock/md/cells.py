"""Cell lists for polydisperse discs, and cell-crossing times.

A *base grid* of square cells of side ``c0`` (about the smallest diameter) covers
the box.  Every disc has a base cell ``(cx, cy)`` and a crossing event when its
centre leaves it: the base cell is the disc's confinement region.

Each species ``s`` has its own *level*: a coarser grid whose cells are
``level_mult[s]`` base cells wide (about one diameter of ``s``), holding the discs
of that species in doubly linked lists.  A disc of species ``s`` looks for
partners of species ``u`` in the level-``u`` cells that cover the base cells within
``reach_k[s, u]`` of its own (:func:`contact_reach` of ``r_s + r_u``).  Small
discs thus scan few big-disc cells and few small-disc cells, and a big disc scans
the small-disc cells around it, so the cost stays bounded for size ratios of 8 and beyond.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from granular_clock.md.branchless import select
from granular_clock.md.layout import G_HEADER, G_NX, G_NY, G_S, NXT, PRV

INF = math.inf

CROSS_LEFT = 0
CROSS_RIGHT = 1
CROSS_DOWN = 2
CROSS_UP = 3


def build_levels(
    W: float,
    H: float,
    diameters: np.ndarray,
    cell_size: float | None = None,
    base_cells_max: int = 4_000_000,
) -> dict[str, np.ndarray | float | int]:
    """Static description of the base grid and the species levels.

    Parameters
    ----------
    W, H : float
        Box size.
    diameters : ndarray, shape [S]
        Diameter of each species.
    cell_size : float, optional
        Wanted base cell side (at least the smallest diameter is not required:
        any positive size is correct); default the smallest diameter.

    Returns
    -------
    dict with ``c0`` (base cell side), ``nx``, ``ny`` and int32 arrays
    ``level_mult``, ``level_nx``, ``level_ny``, ``level_off`` (shape [S]) and
    ``reach_k`` (shape [S, S]); ``n_cells`` the total number of level cells.
    """
    d_min = float(np.min(diameters)) if cell_size is None else float(cell_size)
    nx = max(1, int(math.floor(W / d_min)))
    while nx * max(1, int(math.ceil(H / (W / nx)))) > base_cells_max and nx > 1:
        nx = max(1, nx // 2)
    c0 = W / nx
    ny = max(1, int(math.ceil(H / c0 - 1e-12)))
    S = len(diameters)
    mult = np.array([max(1, int(math.floor(d / c0))) for d in diameters], dtype=np.int32)
    lnx = np.array([(nx + m - 1) // m for m in mult], dtype=np.int32)
    lny = np.array([(ny + m - 1) // m for m in mult], dtype=np.int32)
    off = np.zeros(S, dtype=np.int32)
    total = 0
    for s in range(S):
        off[s] = total
        total += int(lnx[s]) * int(lny[s])
    reach = np.zeros((S, S), dtype=np.int32)
    for s in range(S):
        for u in range(S):
            reach[s, u] = contact_reach(0.5 * (diameters[s] + diameters[u]), c0)
    return {
        "c0": c0,
        "nx": nx,
        "ny": ny,
        "level_mult": mult,
        "level_nx": lnx,
        "level_ny": lny,
        "level_off": off,
        "reach_k": reach,
        "n_cells": total,
    }


def contact_reach(sigma: float, c0: float) -> int:
    """Base cells between the cells of two discs that can touch (centre distance
    ``<= sigma``): ``floor(sigma / c0) + 1``.  That is ``ceil(sigma / c0)`` except
    for a ratio within round-off of an integer, where it keeps one cell of margin
    (a disc's cell follows its crossing events, whose times carry round-off)."""
    return int(math.floor(sigma / c0 + 1e-9)) + 1


def pack_grid(levels: dict) -> np.ndarray:
    """The int64 ``grid`` array of :mod:`granular_clock.md.layout` from
    :func:`build_levels`' description."""
    parts = [
        np.array([levels["nx"], levels["ny"], len(levels["level_mult"])], dtype=np.int64),
        levels["level_mult"],
        levels["level_nx"],
        levels["level_ny"],
        levels["level_off"],
        np.ravel(levels["reach_k"]),
    ]
    return np.concatenate([np.asarray(p, dtype=np.int64) for p in parts])


@numba.njit(cache=True, _nrt=False, inline="always")
def level_shape(grid, s, u):
    """Level ``u`` as seen by a disc of species ``s``: ``(m, row, off, k)``, the
    level's cell multiplier, its cells a row, the index of its first cell in
    ``heads``, and the reach ``reach_k[s, u]`` in base cells."""
    n_species = grid[G_S]
    return (grid[G_HEADER + u], grid[G_HEADER + n_species + u],
            grid[G_HEADER + 3 * n_species + u], grid[G_HEADER + 4 * n_species + s * n_species + u])


@numba.njit(cache=True, _nrt=False)
def level_cell(cx, cy, s, grid):
    """Index in ``heads`` of the level-``s`` cell holding base cell ``(cx, cy)``."""
    m, row, off, _ = level_shape(grid, s, s)
    if m == 1:
        return off + cy * row + cx
    return off + (cy // m) * row + cx // m


@numba.njit(cache=True, _nrt=False)
def level_cells(cx, cy, species, grid, out):
    """:func:`level_cell` of every disc into ``out``; -1 for a base cell off the
    grid (``cx``, ``cy``, ``species`` arrays of one length, species valid)."""
    for i in range(cx.shape[0]):
        inside = (cx[i] >= 0) & (cx[i] < grid[G_NX]) & (cy[i] >= 0) & (cy[i] < grid[G_NY])
        out[i] = level_cell(cx[i], cy[i], species[i], grid) if inside else -1


@numba.njit(cache=True, _nrt=False)
def cell_insert(i, cell, heads, idd):
    """Put disc ``i`` at the head of the list of ``cell``.

    Whether a cell is empty is a coin toss in a gas, so the list updates are
    stores without jumps: a link that does not exist is written to disc ``i``'s own
    row, which is then set (here and in :func:`cell_remove`).
    """
    first = heads[cell]
    idd[select(first >= 0, first, i), PRV] = i
    idd[i, NXT] = first
    idd[i, PRV] = -1
    heads[cell] = i


@numba.njit(cache=True, _nrt=False)
def cell_remove(i, cell, heads, idd):
    """Take disc ``i`` out of the list of ``cell``."""
    p = idd[i, PRV]
    n = idd[i, NXT]
    idd[select(p >= 0, p, i), NXT] = n
    heads[cell] = select(p >= 0, heads[cell], n)
    idd[select(n >= 0, n, i), PRV] = p
    idd[i, NXT] = -1
    idd[i, PRV] = -1


@numba.njit(cache=True, _nrt=False, inline="always")
def cross_step(direction):
    """The base-cell step ``(dcx, dcy)`` of a crossing towards ``direction`` (a
    ``CROSS_*`` code), computed without jumps (the direction is a coin toss)."""
    dcx = np.int64(direction == CROSS_RIGHT) - np.int64(direction == CROSS_LEFT)
    dcy = np.int64(direction == CROSS_UP) - np.int64(direction == CROSS_DOWN)
    return dcx, dcy


@numba.njit(cache=True, _nrt=False)
def crossing_event(x, y, vx, vy, cx, cy, c0, nx, ny, g):
    """Earliest time the centre leaves base cell ``(cx, cy)``; ``(tau, direction)``.

    Crossings out of the grid are never scheduled (a wall is always met first).
    """
    # The signs of the velocity are random in a gas, so the choices here are made
    # without jumps: each candidate's operands are picked (selects, integer
    # arithmetic on comparisons), then one division per axis.  The values are
    # those of the plain if/else version bit for bit (the same operations on the
    # same operands); a missing crossing is ``inf / 1``.
    # horizontal: the right edge if moving right, else the left one
    right = vx > 0.0
    valid_x = (right & (cx < nx - 1)) | ((vx < 0.0) & (cx > 0))
    edge = (cx + np.int64(right)) * c0
    d = max(select(right, edge, x) - select(right, x, edge), 0.0)
    best = select(valid_x, d, INF) / select(valid_x, abs(vx), 1.0)
    # vertical: rise to the top edge if the apex gets there, else fall to the bottom
    h_up = max((cy + 1) * c0 - y, 0.0)
    disc_up = vy * vy - 2.0 * g * h_up
    up = (vy > 0.0) & (cy < ny - 1) & (disc_up >= 0.0)
    h_dn = max(y - cy * c0, 0.0)
    q_dn = vy * vy + 2.0 * g * h_dn
    g_pos = g > 0.0
    rising = vy >= 0.0  # (when falling with g > 0: through the apex first)
    valid_y = up | ((cy > 0) & (g_pos | (vy < 0.0)))
    # (the argument is >= 0, or nan, whenever the root is used)
    root = math.sqrt(max(select(up, disc_up, q_dn), 0.0))
    h = select(up, h_up, h_dn)
    vy_root = vy + root
    # up: 2h / (vy + root); g > 0: (vy + root) / g if rising, else 2h / (root - vy);
    # else (falling): h / (-vy)
    through_apex = (not up) & g_pos & rising
    num = select(through_apex, vy_root, select(up | g_pos, 2.0 * h, h))
    den = select(up, vy_root, select(g_pos, select(rising, g, root - vy), -vy))
    tau = select(valid_y, num, INF) / select(valid_y, den, 1.0)
    # codes: LEFT 0, RIGHT 1, DOWN 2, UP 3; -1 for none
    code_x = np.int64(valid_x) * (np.int64(right) + 1) - 1
    code_y = CROSS_DOWN + np.int64(up)
    nearer = np.int64(tau < best)
    return min(best, tau), code_x + nearer * (code_y - code_x)
