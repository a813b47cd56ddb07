"""Cost per collision at 60,000 discs against 600, measured in paired rounds.

The 60,000-disc state (about 12 MB) does not fit in a core's cache, and how much
of the shared L3 this VM gets changes with the neighbours' load from minute to
minute: two runs of ``engine.py`` minutes apart can differ by 30 % at 60,000
discs and by 15 % at 600.  A ratio of two such runs mixes the engine's scaling
with the host's moods.  This script keeps both systems in one process and
alternates chunks of collisions between them (600, then 60,000, then 600 ...),
so that each 60,000-disc chunk is compared with the 600-disc chunks either side
of it, run under nearly the same host conditions.

It prints each round's rates and ratio, the median ratio, the ratio of the
summed times (the sustained figure: the 60,000-disc chunks' times over the
rounds' 600-disc times, each the mean of the chunks either side, so the first
and last 600-disc chunks count half), and the memory-latency probe of
``engine.py`` before and after.  Both systems run ``Simulation.advance``, the
engine call ``granular-clock simulate`` makes (without its sampling, 0.2-0.6 %
of a run: see ``engine.py``); each starts from the paper's Fig. 1a state and
first runs ``--warm`` collisions.

Usage::

    python benchmarks/scaling.py                       # 10 rounds of 2e6: 2e7 each
    python benchmarks/scaling.py --rounds 4 --chunk 1e6 --large 6000

Not a test: it prints figures and asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from engine import memory_latency_ns, system

from granular_clock.md.simulation import Simulation


def _chunk(sim: Simulation, collisions: int) -> float:
    """Collisions per second of the next ``collisions`` collisions (wall clock)."""
    start = time.perf_counter()
    sim.advance(1e12, max_collisions=sim.collisions + collisions)
    return collisions / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", type=int, default=600, help="reference size (600)")
    parser.add_argument("--large", type=int, default=60000, help="large size (60000)")
    parser.add_argument("--rounds", type=int, default=10, help="rounds (10)")
    parser.add_argument("--chunk", type=float, default=2e6,
                        help="collisions per system per round (2e6)")
    parser.add_argument("--warm", type=float, default=5e5,
                        help="collisions before the first round (5e5)")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    args = parser.parse_args()
    chunk = int(args.chunk)
    latency_before = memory_latency_ns()
    small = Simulation(system(args.small, chunk))
    large = Simulation(system(args.large, chunk))
    for sim in (small, large):
        sim.advance(1e12, max_collisions=int(args.warm))
    rounds = []
    before = _chunk(small, chunk)
    for k in range(args.rounds):
        big = _chunk(large, chunk)
        after = _chunk(small, chunk)
        # the 600-disc rate of this round: the harmonic mean of the chunks either
        # side (the same collisions in each, so the mean of their times)
        ref = 2.0 / (1.0 / before + 1.0 / after)
        rounds.append({"small": ref, "large": big, "ratio": ref / big})
        if not args.json:
            print(f"round {k + 1:2d}: N = {args.small} {ref:>11,.0f}/s   N = {args.large} "
                  f"{big:>9,.0f}/s   cost per collision x{ref / big:.2f}", flush=True)
        before = after
    latency_after = memory_latency_ns()
    ratios = [r["ratio"] for r in rounds]
    sustained = (sum(1.0 / r["large"] for r in rounds) / sum(1.0 / r["small"] for r in rounds))
    summary = {
        "small": args.small,
        "large": args.large,
        "collisions_per_round": chunk,
        "rounds": rounds,
        "median_ratio": statistics.median(ratios),
        "sustained_ratio": sustained,
        "min_ratio": min(ratios),
        "max_ratio": max(ratios),
        "memory_latency_ns": {"before": latency_before, "after": latency_after},
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return
    probe = ", ".join(f"{k} {latency_before[k]:.0f} / {latency_after[k]:.0f} ns"
                      for k in latency_before)
    print(f"cost per collision, N = {args.large} over N = {args.small}: median "
          f"x{summary['median_ratio']:.2f} (rounds x{summary['min_ratio']:.2f} to "
          f"x{summary['max_ratio']:.2f}), over all {args.rounds * chunk:,} collisions "
          f"x{sustained:.2f}")
    print(f"host memory, ns a dependent load before / after: {probe}")


if __name__ == "__main__":
    main()
