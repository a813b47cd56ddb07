"""The box as data: the tables the compiled loop reads, built once in Python.

The partitions of a [`SimulationConfig`][granular_clock.config.SimulationConfig] (``config.layout``:
segments ``x, bottom, top``) become two tables appended to the engine's float parameters ``fp``
(layout in ``granular_clock.md.layout``):

- segments ``[n, 3]``, sorted by ``x`` then ``bottom``, an end on the floor stored
  as ``-inf`` and one on the ceiling as ``+inf`` (the face then reaches as far as
  a disc can: a vibrating plate moves below ``y = 0``);
- corners ``[m, 2]``: every end strictly inside the box, in the order of the
  segments (bottom before top), hence sorted by ``x``;
- columns ``[nx, 6]`` ([`column_table`][granular_clock.md.geometry.column_table]): for each column
  of the base grid, the range of corners a disc there can reach before it leaves the column, and
  where the face scans start, so that the work of one event does not grow with the number of
  segments.

The compartments are the regions between consecutive distinct partition
positions (``config.boundaries``); a disc belongs to the compartment its centre's
``x`` is in ([`compartment_of`][granular_clock.md.geometry.compartment_of]), whatever the heights of
the walls there.
"""

from __future__ import annotations

import math

import numpy as np

from granular_clock.config import SimulationConfig


def segment_table(config: SimulationConfig) -> np.ndarray:
    """The engine's segments ``[n, 3]`` (``x, bottom, top``), float64."""
    rows = []
    for p in config.layout:
        bottom = -math.inf if p.bottom <= 0 else p.bottom
        top = math.inf if p.top >= config.H else p.top
        rows.append((p.x, bottom, top))
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def corner_table(config: SimulationConfig) -> np.ndarray:
    """The corners ``[m, 2]`` (``x, y``): the segments' ends inside the box."""
    rows = []
    for p in config.layout:
        if p.bottom > 0:
            rows.append((p.x, p.bottom))
        if p.top < config.H:
            rows.append((p.x, p.top))
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


#: the columns of [`column_table`][granular_clock.md.geometry.column_table]
COL_LO, COL_HI, COL_CORNER_FIRST, COL_CORNER_END, COL_SEG_RIGHT, COL_SEG_LEFT_END = range(6)
COLUMN_WIDTH = 6


def column_table(segments: np.ndarray, corners: np.ndarray, c0: float, nx: int,
                 r_max: float) -> np.ndarray:
    """Per base-grid column ``cx`` (``[cx c0, (cx + 1) c0]``), what the engine scans
    of the box tables, ``[nx, 6]`` float64 (exact integers for the indices):

    ``COL_LO, COL_HI``
        the reach test: a disc of column ``cx`` whose corner reach ``r + |v_x|
        tau`` (``tau`` its earliest crossing or wall contact) lies strictly
        inside ``(COL_LO, COL_HI)`` can only meet the corners of the range below.
        ``COL_LO = (cx - 2) c0 - r_max``, ``COL_HI = (cx + 3) c0 + r_max``
        (``-inf``/``+inf`` at the box's ends, beyond which there is nothing): a
        disc inside its column has ``|v_x| tau <= c0`` (it leaves the column by
        then), so its reach is at most ``r_max + c0`` and the test passes with a
        cell to spare; should it fail (a disc far out of its column), the engine
        scans every corner.
    ``COL_CORNER_FIRST, COL_CORNER_END``
        the corners with ``x`` in ``[COL_LO - c0, COL_HI + c0]`` (a contiguous
        range: corners are sorted by ``x``; the extra cell absorbs the round-off
        of the reach test);
    ``COL_SEG_RIGHT``
        the first segment with ``x > (cx - 1) c0``: a disc moving right (centre
        at ``x >= cx c0`` up to round-off) meets none before it;
    ``COL_SEG_LEFT_END``
        one past the last segment with ``x <= (cx + 2) c0``: a disc moving left
        meets none after it.

    The scans over these ranges do the very operations of the scans over the
    whole tables on the entries that can matter, so trajectories are unchanged
    bit for bit.
    """
    xs = segments[:, 0]
    px = corners[:, 0]
    if np.any(np.diff(xs) < 0) or np.any(np.diff(px) < 0):
        raise ValueError("segments and corners must be sorted by x")
    out = np.empty((nx, COLUMN_WIDTH), dtype=np.float64)
    for cx in range(nx):
        lo = -math.inf if cx == 0 else (cx - 2) * c0 - r_max
        hi = math.inf if cx == nx - 1 else (cx + 3) * c0 + r_max
        out[cx, COL_LO] = lo
        out[cx, COL_HI] = hi
        out[cx, COL_CORNER_FIRST] = np.searchsorted(px, lo - c0, side="left")
        out[cx, COL_CORNER_END] = np.searchsorted(px, hi + c0, side="right")
        out[cx, COL_SEG_RIGHT] = (0 if cx == 0 else
                                  np.searchsorted(xs, (cx - 1) * c0, side="right"))
        out[cx, COL_SEG_LEFT_END] = (len(xs) if cx == nx - 1 else
                                     np.searchsorted(xs, (cx + 2) * c0, side="right"))
    return out


def compartment_of(x: np.ndarray, config: SimulationConfig) -> np.ndarray:
    """Compartment index (0 = leftmost) of centres ``x`` [N], int64: the number of
    boundaries ``b`` with ``x >= b`` (a centre on a boundary counts to its right,
    as the engine's faces do)."""
    edges = np.asarray(config.boundaries, dtype=np.float64)
    return np.searchsorted(edges, np.asarray(x, dtype=np.float64), side="right").astype(np.int64)


def segment_distance(x: np.ndarray, y: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance of each point ``(x, y)`` [N] to the nearest segment of
    ``segments`` [n, 3] (``inf`` if there are none)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    out = np.full(x.shape, math.inf)
    for xs, bottom, top in segments:
        dy = np.maximum(np.maximum(y - top, bottom - y), 0.0)
        out = np.minimum(out, np.hypot(x - xs, dy))
    return out
