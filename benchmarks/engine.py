"""Engine benchmark: collisions per second on the default system and larger copies.

Runs the same code path as ``granular-clock simulate`` (:func:`simulate`), on the
paper's mixture at ``gamma = 0.58`` (500 small + 100 big discs, size ratio 8,
W = 200, H = 185) and on copies widened to 10x and 100x the discs (W scaled by the
same factor, H kept: same area fraction, same floor coverage, same gamma).  The
start of each run (from the Fig. 1a state) is a transient; the rate printed is
over the whole run, set-up included, per wall-clock second and per CPU second of
the process (the latter is what to compare on a machine shared with other work).

Usage::

    python benchmarks/engine.py                  # N = 600, 6000, 60000
    python benchmarks/engine.py --sizes 600 --collisions 20000000
    python benchmarks/engine.py --json

Not a test: it prints figures and asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

from granular_clock.config import SimulationConfig, paper_species
from granular_clock.md.run import simulate


def system(n_discs: int, collisions: int) -> SimulationConfig:
    base = SimulationConfig()
    factor = n_discs / base.n_discs
    small, big = paper_species()
    species = (small.__class__(small.name, round(small.count * factor), small.diameter),
               big.__class__(big.name, round(big.count * factor), big.diameter))
    return base.replace(species=species, W=base.W * factor, duration=None,
                        collisions=collisions, sample_interval=5.0)


def measure(n_discs: int, collisions: int) -> dict:
    config = system(n_discs, collisions)
    # warm-up: compile (or load from cache) outside the timed run
    simulate(config.replace(collisions=1000), handle_signals=False)
    cpu_start = time.process_time()
    result = simulate(config, handle_signals=False)
    cpu = time.process_time() - cpu_start
    wall = result.wall_seconds
    counts = result.event_counts
    events = sum(v for k, v in counts.items() if k != "tc_elastic")
    return {
        "n_discs": config.n_discs,
        "W": config.W,
        "H": config.H,
        "collisions": result.collisions_this_session,
        "simulated_time": float(result.final["t"]),
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "collisions_per_second": result.collisions_this_session / wall,
        "collisions_per_cpu_second": result.collisions_this_session / cpu,
        "events_per_second": events / wall,
        "events_per_second_by_kind": {k: v / wall for k, v in counts.items()},
        "events_per_collision_by_kind": {
            k: v / max(result.collisions_this_session, 1) for k, v in counts.items()
        },
    }


def overhead(collisions: int) -> dict:
    """CPU cost of sampling (default grid), checkpoints (default interval, and every
    second) and a progress callback, against a bare run of the same trajectory."""
    import tempfile
    from pathlib import Path

    base = system(600, collisions)
    simulate(base.replace(collisions=1000), handle_signals=False)  # warm-up

    def cpu(config, **kwargs) -> float:
        start = time.process_time()
        simulate(config, handle_signals=False, **kwargs)
        return time.process_time() - start

    calls = []
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "bench.h5"
        bare = cpu(base.replace(sample_interval=1e12))
        default = cpu(base, out=out, progress=lambda t, c: calls.append(c))
        frequent = cpu(base.replace(checkpoint_interval=1.0), out=out,
                       progress=lambda t, c: calls.append(c))
    return {
        "bare_cpu_seconds": bare,
        "default_cpu_seconds": default,
        "checkpoint_every_second_cpu_seconds": frequent,
        "default_overhead_percent": 100 * (default - bare) / bare,
        "checkpoint_every_second_overhead_percent": 100 * (frequent - bare) / bare,
    }


def startup_seconds() -> float:
    """Wall time of a second, cached CLI run of a tiny simulation."""
    cmd = [sys.executable, "-m", "granular_clock.cli", "simulate", "--duration", "0.01",
           "--quiet", "--out", "/tmp/_gc_startup.h5"]
    subprocess.run(cmd, check=True, capture_output=True)  # first: may compile
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="600,6000,60000",
                        help="comma-separated disc counts (600,6000,60000)")
    parser.add_argument("--collisions", type=float, default=2e6,
                        help="collisions per run (2e6)")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    parser.add_argument("--no-overhead", action="store_true",
                        help="skip the sampling/checkpoint/progress overhead measurement")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    rows = [measure(n, int(args.collisions)) for n in sizes]
    startup = startup_seconds()
    costs = None if args.no_overhead else overhead(int(args.collisions))
    if args.json:
        print(json.dumps({"runs": rows, "cli_startup_seconds": startup, "overhead": costs},
                         indent=2))
        return
    base = rows[0]["collisions_per_second"]
    for row in rows:
        kinds = ", ".join(f"{k} {v:,.0f}/s" for k, v in row["events_per_second_by_kind"].items())
        print(f"N = {row['n_discs']:>6}: {row['collisions_per_second']:>11,.0f} collisions/s "
              f"(cost per collision x{base / row['collisions_per_second']:.2f} of N = "
              f"{rows[0]['n_discs']}), {row['events_per_second']:,.0f} events/s, "
              f"{row['collisions']:,} collisions in {row['wall_seconds']:.1f} s "
              f"({row['collisions_per_cpu_second']:,.0f} per CPU second)")
        print(f"           events by kind: {kinds}")
    print(f"second CLI run start-up (tiny run, cached kernels): {startup:.2f} s")
    if costs is not None:
        print(f"sampling every 5 time units + file with checkpoints every 60 s + progress: "
              f"{costs['default_overhead_percent']:+.1f} % CPU over a bare run; with a "
              f"checkpoint every second: "
              f"{costs['checkpoint_every_second_overhead_percent']:+.1f} %")


if __name__ == "__main__":
    main()
