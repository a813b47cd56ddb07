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

from granular_clock.md.layout import G_HEADER, G_S, NXT, PRV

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


@numba.njit(cache=True, _nrt=False)
def level_cell(cx, cy, s, grid):
    """Index in ``heads`` of the level-``s`` cell holding base cell ``(cx, cy)``."""
    n_species = grid[G_S]
    m = grid[G_HEADER + s]
    row = grid[G_HEADER + n_species + s]
    off = grid[G_HEADER + 3 * n_species + s]
    if m == 1:
        return off + cy * row + cx
    return off + (cy // m) * row + cx // m


@numba.njit(cache=True, _nrt=False)
def cell_insert(i, cell, heads, idd):
    """Put disc ``i`` at the head of the list of ``cell``."""
    first = heads[cell]
    idd[i, NXT] = first
    idd[i, PRV] = -1
    if first >= 0:
        idd[first, PRV] = i
    heads[cell] = i


@numba.njit(cache=True, _nrt=False)
def cell_remove(i, cell, heads, idd):
    """Take disc ``i`` out of the list of ``cell``."""
    p = idd[i, PRV]
    n = idd[i, NXT]
    if p >= 0:
        idd[p, NXT] = n
    else:
        heads[cell] = n
    if n >= 0:
        idd[n, PRV] = p
    idd[i, NXT] = -1
    idd[i, PRV] = -1


@numba.njit(cache=True, _nrt=False)
def crossing_event(x, y, vx, vy, cx, cy, c0, nx, ny, g):
    """Earliest time the centre leaves base cell ``(cx, cy)``; ``(tau, direction)``.

    Crossings out of the grid are never scheduled (a wall is always met first).
    """
    best = INF
    code = -1
    if vx > 0.0 and cx < nx - 1:
        best = max((cx + 1) * c0 - x, 0.0) / vx
        code = CROSS_RIGHT
    elif vx < 0.0 and cx > 0:
        best = max(x - cx * c0, 0.0) / (-vx)
        code = CROSS_LEFT
    # vertical: rise to the top edge if the apex gets there, else fall to the bottom
    tau = INF
    up = False
    if vy > 0.0 and cy < ny - 1:
        h = max((cy + 1) * c0 - y, 0.0)
        disc = vy * vy - 2.0 * g * h
        if disc >= 0.0:
            tau = 2.0 * h / (vy + math.sqrt(disc))
            up = True
    if not up and cy > 0:
        h = max(y - cy * c0, 0.0)
        if g > 0.0:
            if vy >= 0.0:
                tau = (vy + math.sqrt(vy * vy + 2.0 * g * h)) / g
            else:
                tau = 2.0 * h / (math.sqrt(vy * vy + 2.0 * g * h) - vy)
        elif vy < 0.0:
            tau = h / (-vy)
    if tau < best:
        best = tau
        code = CROSS_UP if up else CROSS_DOWN
    return best, code
