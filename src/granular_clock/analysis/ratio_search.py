"""Where does the clock tick at other size ratios?  Sweeps of ``gamma`` over boxes
of several size ratios and widths, and their regimes in one map (docs/ratio.md).

The boxes keep the paper's 500 small + 100 big discs and ``H = 185`` (so that
``gamma = T_G / (m g H)`` means the same) and change the big discs' diameter and
the width ``W``.  What sets the regimes most is the number of layers of discs
covering the floor, ``(N_small sigma_small + N_big sigma_big) / W`` (6.5 in the
default box): the boxes below match it at ratios 4 and 6, and at ratio 4 also try
the default's width (4.5 layers).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from granular_clock.config import SimulationConfig, paper_species


@dataclass(frozen=True)
class Box:
    """One box of the search: a name, the size ratio, the width (and the disc
    numbers, the paper's by default)."""

    name: str
    size_ratio: float
    W: float
    n_small: int = 500
    n_big: int = 100

    def config(self, base: SimulationConfig | None = None) -> SimulationConfig:
        base = SimulationConfig() if base is None else base
        small, big = paper_species(self.size_ratio)
        species = (small.__class__(small.name, self.n_small, small.diameter, small.mass),
                   big.__class__(big.name, self.n_big, big.diameter, big.mass))
        return base.replace(species=species, W=float(self.W))

    @property
    def coverage(self) -> float:
        """Layers of discs on the floor, ``(N_small + N_big ratio) / W``."""
        return (self.n_small + self.n_big * self.size_ratio) / self.W

    def label(self) -> str:
        return f"ratio {self.size_ratio:g}, W = {self.W:g} ({self.coverage:.1f} layers)"


#: The boxes searched (docs/ratio.md): the default, ratio 4 at the default's floor
#: coverage and at a thinner one (the default's width), ratio 6 at the default's
#: coverage.
BOXES = (
    Box("r8_W200", 8.0, 200.0),
    Box("r4_W138", 4.0, 138.0),
    Box("r4_W200", 4.0, 200.0),
    Box("r6_W169", 6.0, 169.0),
)
#: The ``gamma`` values of each sweep.
GAMMAS = (0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
#: Higher ``gamma`` for the box still clustered at 1.0 (a second sweep of it
#: into ``<name>_hi``: a sweep folder holds one sweep).
HIGH_GAMMAS = (1.4, 2.0, 3.0)
HIGH_BOXES = ("r4_W138",)
#: Between 1 and 1.4 for the ratio-4 box at the default's coverage, where it goes
#: from one cluster to homogeneous (into ``<name>_mid``).
MID_GAMMAS = {"r4_W138": (1.1, 1.2, 1.3)}


def run_search(out_dir: str | Path, *, boxes: Sequence[Box] = BOXES,
               gammas: Sequence[float] = GAMMAS, seeds: int = 2, duration: float = 40000.0,
               scheduler: str | None = None, max_workers: int | None = None,
               base: SimulationConfig | None = None, progress: bool = False,
               high_gammas: Sequence[float] = HIGH_GAMMAS,
               high_boxes: Sequence[str] = HIGH_BOXES,
               ) -> list[tuple[Box, list[dict[str, Any]]]]:
    """One sweep a box into ``out_dir/<box name>`` (complete run files are read,
    not run again), and for ``high_boxes`` a second one at ``high_gammas`` into
    ``out_dir/<box name>_hi``; returns each box with its sweeps' rows.  The points and seeds
    are those of ``granular-clock sweep --values G1,G2,... --seeds K`` (seed
    ``base.seed + index``), so the command and this function share their files."""
    from granular_clock.analysis.sweep import run_sweep

    out = Path(out_dir)
    results = []
    for box in boxes:
        config = box.config(base).replace(duration=float(duration), collisions=None)
        rows: list[dict[str, Any]] = []
        passes = [(box.name, gammas)]
        if box.name in high_boxes and high_gammas:
            passes.append((f"{box.name}_hi", high_gammas))
        if box.name in MID_GAMMAS and high_gammas:
            passes.append((f"{box.name}_mid", MID_GAMMAS[box.name]))
        for folder, values_of_pass in passes:
            values = [float(g) for g in values_of_pass for _ in range(seeds)]
            sweep = run_sweep(config, "gamma", values, out_dir=out / folder,
                              scheduler=scheduler, max_workers=max_workers, progress=progress)
            rows += list(sweep.rows)
        results.append((box, rows))
    return results


def read_search(out_dir: str | Path, boxes: Sequence[Box] = BOXES
                ) -> list[tuple[Box, list[dict[str, Any]]]]:
    """The boxes' sweeps already in ``out_dir`` (``sweep.json`` of each), without
    running anything; boxes with no sweep are left out."""
    import json

    results = []
    for box in boxes:
        rows = []
        for folder in (box.name, f"{box.name}_mid", f"{box.name}_hi"):
            path = Path(out_dir) / folder / "sweep.json"
            if path.is_file():  # (a point not run yet is a null row)
                rows += [r for r in json.loads(path.read_text())["rows"] if r]
        if rows:
            results.append((box, rows))
    return results


def plot_search(results: Sequence[tuple[Box, Sequence[dict[str, Any]]]],
                path: str | Path | None = None):
    """The regime map of the search
    ([`granular_clock.plots.sweep.plot_regime_map`][granular_clock.plots.sweep.plot_regime_map])."""
    import matplotlib.pyplot as plt

    from granular_clock.plots.sweep import plot_regime_map

    fig, ax = plt.subplots(figsize=(9.5, 1.2 + 0.7 * len(results)), constrained_layout=True)
    durations = {float(r.get("t_end") or 0) for _, rows in results for r in rows}
    plot_regime_map([(box.label(), rows) for box, rows in results], ax=ax,
                    title="regimes by size ratio and box (500 small + 100 big discs, H = 185; "
                          f"runs of {max(durations, default=0):g} time units)")
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def search_table(results: Sequence[tuple[Box, Sequence[dict[str, Any]]]]) -> str:
    """Markdown table: per box and ``gamma``, the regimes of the replicas and the
    median period of the periodic ones."""
    import numpy as np

    gammas = sorted({float(r["gamma"]) for _, rows in results for r in rows})
    head = "| box | " + " | ".join(f"gamma = {g:g}" for g in gammas) + " |"
    lines = [head, "|" + "---|" * (len(gammas) + 1)]
    for box, rows in results:
        cells = []
        for g in gammas:
            group = [r for r in rows if float(r["gamma"]) == g]
            regimes = "/".join(str(r.get("regime") or "-") for r in group)
            periods = [r["period"] for r in group
                       if r.get("regime") == "periodic" and r.get("period")]
            cell = regimes + (f" (T {np.median(periods):.0f})" if periods else "")
            cells.append(cell)
        lines.append(f"| {box.label()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
