"""The box as data: the tables the compiled loop reads, built once in Python.

The partitions of a :class:`~granular_clock.config.SimulationConfig`
(``config.layout``: segments ``x, bottom, top``) become two tables appended to the
engine's float parameters ``fp`` (layout in :mod:`granular_clock.md.layout`):

- segments ``[n, 3]``, sorted by ``x`` then ``bottom``, an end on the floor stored
  as ``-inf`` and one on the ceiling as ``+inf`` (the face then reaches as far as
  a disc can: a vibrating plate moves below ``y = 0``);
- corners ``[m, 2]``: every end strictly inside the box, in the order of the
  segments (bottom before top).

The compartments are the regions between consecutive distinct partition
positions (``config.boundaries``); a disc belongs to the compartment its centre's
``x`` is in (:func:`compartment_of`), whatever the heights of the walls there.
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
