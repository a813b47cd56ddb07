"""Engine benchmark: collisions per second on the default system and larger copies.

Runs the same code path as ``granular-clock simulate`` (:func:`simulate`), on the
paper's mixture at ``gamma = 0.58`` (500 small + 100 big discs, size ratio 8,
W = 200, H = 185) and on copies widened to 10x and 100x the discs (W scaled by the
same factor, H kept: same area fraction, same floor coverage, same gamma).  The
start of each run (from the Fig. 1a state) is a transient.  Two rates are
printed: collisions per wall-clock second of the run's loop (``simulate``'s own
timer: sampling, checkpoints and progress included, the set-up -- placing the
discs, the first predictions -- excluded), and collisions per CPU second of the
whole ``simulate()`` call, set-up included (about 1 s of the 60,000-disc run).

Usage::

    python benchmarks/engine.py                  # N = 600, 6000, 60000
    python benchmarks/engine.py --sizes 600 --collisions 20000000
    python benchmarks/engine.py --json
    python benchmarks/engine.py --sizes 600 --box five-windows   # five compartments

``--box five-windows``: the same discs in five compartments, each of the four
partitions (``x = 40, 80, 120, 160`` at N = 600) a full-height wall with a window
from ``y = 60`` to ``75`` (eight segments, eight corners).

It also prints the latency of a random walk over 1, 8 and 64 MB before and after
the runs: how much of the shared L3 the VM has at the time, which moves the
60,000-disc figure by tens of percent (see ``memory_latency_ns``).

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


def system(n_discs: int, collisions: int, box: str = "default",
           initial: str = "segregated") -> SimulationConfig:
    base = SimulationConfig()
    factor = n_discs / base.n_discs
    small, big = paper_species()
    species = (small.__class__(small.name, round(small.count * factor), small.diameter),
               big.__class__(big.name, round(big.count * factor), big.diameter))
    config = base.replace(species=species, W=base.W * factor, duration=None,
                          collisions=collisions, sample_interval=5.0, initial=initial)
    if box == "five-windows":
        from granular_clock.config import Partition

        parts = []
        for k in range(1, 5):
            x = config.W * k / 5
            parts += [Partition(x, 0.0, 60.0), Partition(x, 75.0, config.H)]
        config = config.replace(partitions=tuple(parts))
    return config


def measure(n_discs: int, collisions: int, box: str = "default",
            initial: str = "segregated") -> dict:
    config = system(n_discs, collisions, box, initial)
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
    """What the run adds to the compiled loop on the default system: a run of
    ``collisions`` collisions through :func:`simulate` with a run file (sampling,
    checkpoints every ``checkpoint_interval`` wall seconds, the crossing record)
    and a progress callback, timed from inside: the share of the run's wall time
    spent outside the engine calls (``RunResult.engine_seconds``).  One process,
    no A/B timing of two runs (too noisy on a shared VM)."""
    import tempfile
    from pathlib import Path

    config = system(600, collisions).replace(checkpoint_interval=1.0)
    simulate(config.replace(collisions=1000), handle_signals=False)  # compile / load
    calls = [0]

    def progress(t: float, n: int) -> None:
        calls[0] += 1

    with tempfile.TemporaryDirectory() as folder:
        result = simulate(config, out=Path(folder) / "bench.h5", progress=progress,
                          handle_signals=False)
    outside = result.wall_seconds - result.engine_seconds
    return {
        "wall_seconds": result.wall_seconds,
        "engine_seconds": result.engine_seconds,
        "outside_percent": 100 * outside / result.wall_seconds,
        "samples": int(len(result.timeseries["t"])),
        "progress_calls": calls[0],
        "crossings": int(len(result.crossings["t"])) if result.crossings is not None else 0,
        "collisions_per_second": result.collisions_per_second,
    }


def _seconds_per_progress_call(config: SimulationConfig) -> float:
    """Cost of one call of the CLI's progress bar (drawn to /dev/null)."""
    import os
    from unittest import mock

    from granular_clock.md.commands import TerminalProgress

    with open(os.devnull, "w") as sink, mock.patch("sys.stderr", sink):
        bar = TerminalProgress(config.replace(duration=1e9, collisions=None))
        start = time.perf_counter()
        for k in range(1, 2001):
            bar(float(k), 1000 * k)
        per_call = (time.perf_counter() - start) / 2000
        bar.close()
    return per_call


def memory_latency_ns(sizes_mb=(1, 8, 64), steps: int = 2_000_000) -> dict[str, float]:
    """Nanoseconds per dependent load of a random walk over arrays of the given
    sizes (one 8-byte link a 64-byte line; from 2 MiB on, on huge pages like the
    engine's large arrays).

    A reading of the host's state, printed with the rates: the 60,000-disc
    state is about 12 MB, and what the VM gets of the shared L3 changes with
    the neighbours' load (8 MB: about 60 ns on a quiet host, over 120 ns on a
    busy one, when most of those loads go to memory).
    """
    import numba
    import numpy as np

    from granular_clock.md.state import aligned_array

    @numba.njit
    def walk(links, steps):
        j = 0
        for _ in range(steps):
            j = links[j]
        return j

    out = {}
    for mb in sizes_mb:
        lines = mb * (1 << 20) // 64
        order = np.random.default_rng(0).permutation(lines)
        links = aligned_array(lines * 8, np.int64)
        links[order * 8] = np.roll(order, -1) * 8
        walk(links, lines)  # (touches every line once: page faults, TLB)
        start = time.perf_counter()
        walk(links, steps)
        out[f"{mb}MB"] = 1e9 * (time.perf_counter() - start) / steps
    return out


def startup_seconds() -> float:
    """Wall time of a second, cached CLI run of a tiny simulation."""
    cmd = [sys.executable, "-m", "granular_clock.cli", "simulate", "--duration", "0.01",
           "--quiet", "--overwrite", "--out", "/tmp/_gc_startup.h5"]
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
    parser.add_argument("--box", choices=["default", "five-windows"], default="default",
                        help="the box: the paper's, or five compartments with windows")
    parser.add_argument("--initial", choices=["segregated", "random"], default="segregated",
                        help="initial state (segregated: the paper's Fig. 1a; with five "
                             "compartments species 0 then fills the first one)")
    parser.add_argument("--no-overhead", action="store_true",
                        help="skip the sampling/checkpoint/progress overhead measurement")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    latency_before = memory_latency_ns()
    rows = [measure(n, int(args.collisions), args.box, args.initial) for n in sizes]
    latency_after = memory_latency_ns()
    startup = startup_seconds()
    costs = None if args.no_overhead else overhead(int(args.collisions))
    if args.json:
        print(json.dumps({"runs": rows, "cli_startup_seconds": startup, "overhead": costs,
                          "memory_latency_ns": {"before": latency_before,
                                                "after": latency_after}}, indent=2))
        return
    base = rows[0]["collisions_per_second"]
    probe = ", ".join(f"{k} {latency_before[k]:.0f} / {latency_after[k]:.0f} ns"
                      for k in latency_before)
    print(f"host memory, ns a dependent load before / after the runs: {probe}")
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
        print(f"the run around the engine (N = 600, a file, checkpoints every second, "
              f"progress): {costs['outside_percent']:.2f} % of the run's wall time outside "
              f"the engine calls ({costs['samples']} samples, {costs['progress_calls']} "
              f"progress calls, {costs['crossings']} crossings recorded; "
              f"{costs['collisions_per_second']:,.0f} collisions/s)")


if __name__ == "__main__":
    main()
