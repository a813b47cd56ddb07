"""Resident memory of a large run with many snapshots (issue: memory bounded).

Runs ``--n-small`` small and a quarter as many big discs (60,000 in all by
default, the default system widened at the same area fraction) with a snapshot
every ``duration / snapshots`` to an append-only run file, and prints the peak
resident set size of the process and the size of what it wrote.  Snapshots are
appended to the file at each checkpoint and whenever 64 MB of them wait, so the
peak should stay far below the snapshots' total size.

    .venv/bin/python benchmarks/memory.py                 # 60,000 discs, 1,000 snapshots
    .venv/bin/python benchmarks/memory.py --discs 6000 --snapshots 200
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.run import simulate


def widened(n_discs: int) -> SimulationConfig:
    base = SimulationConfig()
    scale = n_discs / base.n_discs
    species = tuple(Species(s.name, int(round(s.count * scale)), s.diameter, s.mass)
                    for s in base.species)
    return base.replace(species=species, W=base.W * scale)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--discs", type=int, default=60_000)
    parser.add_argument("--snapshots", type=int, default=1000)
    parser.add_argument("--duration", type=float, default=0.5)
    args = parser.parse_args()
    config = widened(args.discs).replace(
        duration=args.duration, snapshot_interval=args.duration / args.snapshots,
        sample_interval=args.duration / 100)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    with tempfile.TemporaryDirectory(dir=".") as tmp:
        path = Path(tmp) / "big.h5"
        start = time.perf_counter()
        result = simulate(config, out=path, handle_signals=False)
        wall = time.perf_counter() - start
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        frames = len(result.snapshots["t"])
        raw = frames * config.n_discs * 4 * 8 / 2**20
        print(f"{config.n_discs:,} discs, {frames} snapshots ({raw:,.0f} MB raw, "
              f"{path.stat().st_size / 2**20:,.0f} MB in the file), "
              f"{result.collisions:,} collisions in {wall:.1f} s")
        print(f"peak resident memory {peak:,.0f} MB (before the run: {before:,.0f} MB)")


if __name__ == "__main__":
    main()
