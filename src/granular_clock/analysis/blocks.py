"""Standard errors within one run, from blocks.

A clock's consecutive cycles are correlated (a long cycle tends to follow a long
one), so the spread of the cycles over ``sqrt(count)`` would understate the error
of their mean.  Here the cycles (or the stationary record) are cut into
consecutive, non-overlapping blocks, a block's value is computed on its own, and
the standard error of the whole-run value is ``std(block values) / sqrt(B)``:
honest when a block is longer than the correlation
([`CYCLES_A_BLOCK`][granular_clock.analysis.blocks.CYCLES_A_BLOCK] cycles; time blocks of at least
[`PERIODS_A_BLOCK`][granular_clock.analysis.blocks.PERIODS_A_BLOCK] periods), and not given
(``None``) with fewer than [`MIN_BLOCKS`][granular_clock.analysis.blocks.MIN_BLOCKS] blocks.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Consecutive cycles a block (for the mean cycle period and amplitude).
CYCLES_A_BLOCK = 3
#: Shortest time block, in spectral periods (the asymmetry amplitude without cycles).
PERIODS_A_BLOCK = 3.0
#: Fewest blocks that give an error.
MIN_BLOCKS = 4
#: Most time blocks.
MAX_BLOCKS = 10


def block_error(values: ArrayLike, per_block: int = CYCLES_A_BLOCK) -> float | None:
    """Standard error of the mean of ``values`` (one per cycle, in order) from
    blocks of ``per_block`` consecutive values; ``None`` with too few blocks."""
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    blocks = x.size // max(int(per_block), 1)
    if blocks < MIN_BLOCKS:
        return None
    means = x[: blocks * per_block].reshape(blocks, per_block).mean(axis=1)
    return float(np.std(means, ddof=1) / math.sqrt(blocks))


def time_blocks(t: ArrayLike, period: float) -> list[NDArray[np.intp]]:
    """Index ranges of consecutive blocks of the record ``t``, each at least
    [`PERIODS_A_BLOCK`][granular_clock.analysis.blocks.PERIODS_A_BLOCK] periods long, at most
    [`MAX_BLOCKS`][granular_clock.analysis.blocks.MAX_BLOCKS] of them."""
    t = np.asarray(t, dtype=np.float64)
    if not (math.isfinite(period) and period > 0) or t.size < 2:
        return []
    count = min(MAX_BLOCKS, int((t[-1] - t[0]) / (PERIODS_A_BLOCK * period)))
    if count < MIN_BLOCKS:
        return []
    return list(np.array_split(np.arange(t.size), count))


def cycle_blocks(t: ArrayLike, crossing_times: ArrayLike,
                 per_block: int = CYCLES_A_BLOCK) -> list[NDArray[np.intp]]:
    """Index ranges of blocks of ``per_block`` whole cycles (between the up-crossing
    times of ``granular_clock.analysis.cycles``): a statistic of a periodic signal over a block then
    covers whole cycles (blocks cut anywhere share the cut cycle, which makes neighbouring blocks
    anticorrelated and their spread an
    overestimate)."""
    t = np.asarray(t, dtype=np.float64)
    edges = np.asarray(crossing_times, dtype=np.float64)[::max(int(per_block), 1)]
    if edges.size - 1 < MIN_BLOCKS:
        return []
    cuts = np.searchsorted(t, edges)
    return [np.arange(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]


def time_block_error(t: ArrayLike, period: float,
                     statistic: Callable[[NDArray[np.intp]], float],
                     crossing_times: ArrayLike | None = None) -> float | None:
    """Standard error of a whole-record statistic from its values on blocks of the
    record (``statistic(indices)`` computes it on a block): blocks of whole cycles
    ([`cycle_blocks`][granular_clock.analysis.blocks.cycle_blocks]) when ``crossing_times`` are
    given and enough, else the time blocks of
    [`time_blocks`][granular_clock.analysis.blocks.time_blocks]."""
    blocks = [] if crossing_times is None else cycle_blocks(t, crossing_times)
    if not blocks:
        blocks = time_blocks(t, period)
    if not blocks:
        return None
    values = np.array([statistic(b) for b in blocks], dtype=np.float64)
    values = values[np.isfinite(values)]
    if values.size < MIN_BLOCKS:
        return None
    return float(np.std(values, ddof=1) / math.sqrt(values.size))


def per_cycle_lags(reference_crossings: ArrayLike, crossings: ArrayLike) -> NDArray[np.float64]:
    """Lag of a signal behind a reference, cycle by cycle, in cycles in ``(-1/2,
    1/2]``: for each reference cycle ``[c_k, c_(k+1))``, the first up-crossing ``b``
    of the signal at or after ``c_k``, ``(b - c_k) / (c_(k+1) - c_k)`` wrapped.  Its
    mean is the phase lag's cycle-by-cycle estimate; its block error the phase
    lag's within-run error."""
    c = np.asarray(reference_crossings, dtype=np.float64)
    b = np.asarray(crossings, dtype=np.float64)
    if c.size < 2:
        return np.zeros(0)
    j = np.searchsorted(b, c[:-1], side="left")
    kept = j < b.size  # (the reference cycles after the signal's last up-crossing)
    v = (b[j[kept]] - c[:-1][kept]) / np.diff(c)[kept]
    return (v + 0.5) % 1.0 - 0.5
