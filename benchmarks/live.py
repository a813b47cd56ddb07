"""Frames per second of the live view, and the engine's speed while watched.

Starts ``granular-clock live`` (the default system, or ``--discs N`` widened at the
same area fraction), reads its event stream as a viewer would for ``--seconds``,
and prints the frames received per second and the collisions per second the
engine made meanwhile (from the frames' collision counts), then the same
engine's rate unwatched (``Simulation.advance`` in this process) for comparison.

    .venv/bin/python benchmarks/live.py                  # 600 discs
    .venv/bin/python benchmarks/live.py --discs 60000
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import urllib.request

from granular_clock.config import SimulationConfig, Species
from granular_clock.md.simulation import Simulation


def widened(n: int) -> SimulationConfig:
    base = SimulationConfig()
    k = n / base.n_discs
    return base.replace(species=tuple(Species(s.name, round(s.count * k), s.diameter, s.mass)
                                      for s in base.species), W=base.W * k)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--discs", type=int, default=600)
    parser.add_argument("--seconds", type=float, default=15.0)
    args = parser.parse_args()
    config = widened(args.discs)
    flags = ["--n-small", str(config.species[0].count), "--n-big", str(config.species[1].count),
             "--W", str(config.W)]
    proc = subprocess.Popen([sys.executable, "-m", "granular_clock.cli", "live", *flags,
                             "--out", "/tmp/benchmark-live.h5", "--overwrite", "--quiet"],
                            stdout=subprocess.PIPE, text=True)
    url = proc.stdout.readline().split()[2]
    frames = []
    try:
        base, _, query = url.partition("?")  # the page's address carries the token
        with urllib.request.urlopen(f"{base}stream?{query}", timeout=120) as stream:
            start = None
            while True:
                line = stream.readline()
                if not line.startswith(b"data: "):
                    continue
                frame = json.loads(line[6:])
                now = time.perf_counter()
                if start is None:
                    start = now
                frames.append((now, frame["collisions"]))
                if now - start > args.seconds:
                    break
    finally:
        proc.terminate()
        proc.wait(60)
    (t0, c0), (t1, c1) = frames[1], frames[-1]
    watched = (c1 - c0) / (t1 - t0)
    print(f"{config.n_discs:,} discs: {(len(frames) - 2) / (t1 - t0):.1f} frames/s received, "
          f"engine {watched:,.0f} collisions/s while watched")
    sim = Simulation(config)
    sim.advance(1e12, max_collisions=200_000)
    n = max(int(watched * args.seconds / 2), 200_000)
    start = time.perf_counter()
    sim.advance(1e12, max_collisions=sim.collisions + n)
    alone = n / (time.perf_counter() - start)
    print(f"unwatched, same system: {alone:,.0f} collisions/s; watched/unwatched = "
          f"{watched / alone:.2f}")


if __name__ == "__main__":
    main()
