"""What a box with more walls costs: the default box against five compartments with windows.

A measurement, not a test.  Both boxes hold the same discs (the paper's 500 + 100,
``W = 200``, ``H = 185``) started from ``initial = "random"`` at one ``gamma`` and
relaxed for ``--warm-up`` collisions; then, in one process (so both see the same
host), they are advanced in turn by chunks of ``--chunk`` collisions for
``--rounds`` rounds, the order alternating, and the CPU time of every chunk is
kept.  Printed:

- the cost per disc--disc collision of the five-window box relative to the
  default, per round (median, quartiles, and the ratio of the totals);
- the events per collision of each kind, and the same ratio per event;
- with ``--kernels``, the cost of the engine's parts on a frozen state of each
  box (every disc predicted afresh, then incrementally as after a crossing from
  the left, its flat-wall contacts, its cell crossing): the generality's cost per
  event with the event mix taken out.

Usage::

    .venv/bin/python benchmarks/box_cost.py                      # gamma 0.58
    .venv/bin/python benchmarks/box_cost.py --gamma 2.0 --rounds 20 --kernels
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np
from engine import system  # benchmarks/engine.py: the benchmark's systems

from granular_clock.config import SimulationConfig
from granular_clock.md import engine
from granular_clock.md.box import box_wall_event
from granular_clock.md.cells import crossing_event
from granular_clock.md.flight import advance
from granular_clock.md.layout import CX, CY, P_C0, P_G, RADIUS, VX, VY, X, Y
from granular_clock.md.simulation import Simulation

BOXES = ("default", "five-windows")


def box_config(box: str, gamma: float) -> SimulationConfig:
    """``engine.py``'s system of 600 discs in ``box`` (the default one, or five
    compartments whose full-height walls each have a window from y = 60 to 75),
    from ``initial = "random"``, at ``gamma``."""
    return system(600, 10**12, box, "random").replace(gamma=gamma)


def _events(sim: Simulation, before: dict[str, int], n: int) -> dict[str, float]:
    return {k: (v - before.get(k, 0)) / n for k, v in sim.event_counts.items()}


def rotation(gamma: float, rounds: int, chunk: int, warm_up: int) -> None:
    """The in-process rotation of the two boxes (see the module doc)."""
    sims = []
    for box in BOXES:
        sim = Simulation(box_config(box, gamma))
        sim.advance(1e300, warm_up)
        sims.append(sim)
    counts0 = [dict(s.event_counts) for s in sims]
    start = [s.collisions for s in sims]
    per: list[list[float]] = [[], []]
    for r in range(rounds):
        for k in (0, 1) if r % 2 == 0 else (1, 0):
            sim = sims[k]
            n0 = sim.collisions
            cpu = time.process_time()
            sim.advance(1e300, n0 + chunk)
            per[k].append((time.process_time() - cpu) / (sim.collisions - n0))
    ratios = [b / a for a, b in zip(*per, strict=True)]
    q1, _, q3 = statistics.quantiles(ratios, n=4)
    mixes = [_events(s, c, s.collisions - n) for s, c, n in zip(sims, counts0, start, strict=True)]
    totals = [sum(v for k, v in m.items() if k != "tc_elastic") for m in mixes]
    total_ratio = sum(per[1]) / sum(per[0])
    print(f"gamma = {gamma}: {rounds} rounds of {chunk:,} collisions each")
    for box, times, mix, tot in zip(BOXES, per, mixes, totals, strict=True):
        kinds = " ".join(f"{k} {v:.3f}" for k, v in mix.items() if k != "tc_elastic")
        print(f"  {box:>12}: {1 / statistics.median(times):>9,.0f} collisions per CPU "
              f"second; {tot:.3f} events a collision ({kinds})")
    print(f"  five-windows / default, per collision: median x{statistics.median(ratios):.3f} "
          f"(quartiles {q1:.3f}-{q3:.3f}), totals x{total_ratio:.3f}; events a collision "
          f"x{totals[1] / totals[0]:.3f}, so per event x{total_ratio * totals[0] / totals[1]:.3f}")


@numba.njit(cache=False)
def _full(reps, fd, idd, heads, fp, grid, scratch, t, order):
    for _ in range(reps):
        for i in order:
            engine.predict(i, t, -1, -1, fd, idd, heads, fp, grid, scratch, None)


@numba.njit(cache=False)
def _incremental(reps, fd, idd, heads, fp, grid, scratch, t, order):
    for _ in range(reps):
        for i in order:
            engine.predict(i, t, max(idd[i, CX] - 1, 0), idd[i, CY], fd, idd, heads, fp,
                           grid, scratch, None)


@numba.njit(cache=False)
def _walls(reps, fd, idd, fp, t, order):
    s = 0
    for _ in range(reps):
        for i in order:
            s += box_wall_event(fd[i, X], fd[i, Y], fd[i, VX], fd[i, VY], fd[i, RADIUS], t,
                                fp, None, idd[i, CX])[1]
    return s


@numba.njit(cache=False)
def _crossing(reps, fd, idd, fp, grid, order):
    s = 0
    for _ in range(reps):
        for i in order:
            s += crossing_event(fd[i, X], fd[i, Y], fd[i, VX], fd[i, VY], idd[i, CX],
                                idd[i, CY], fp[P_C0], grid[0], grid[1], fp[P_G])[1]
    return s


def kernels(gamma: float, warm_up: int, reps: int = 200) -> None:
    """Nanoseconds a disc of the engine's parts on a frozen state of each box."""
    for box in BOXES:
        sim = Simulation(box_config(box, gamma))
        sim.advance(1e300, warm_up)
        st = sim.state
        fd, idd, t = st["fdisc"], st["idisc"], sim.time
        for i in range(fd.shape[0]):  # every flight brought to now
            advance(fd, i, t, float(sim.fp[P_G]))
        # the discs in a random order, as the events take them (in index order,
        # neighbours in space follow each other, and so do the branches they take)
        order = np.random.default_rng(1).permutation(fd.shape[0])
        parts = {
            "full prediction": (_full, (fd, idd, st["heads"], sim.fp, sim.grid, sim._scratch, t,
                                        order)),
            "incremental prediction": (_incremental, (fd, idd, st["heads"], sim.fp, sim.grid,
                                                      sim._scratch, t, order)),
            "flat walls": (_walls, (fd, idd, sim.fp, t, order)),
            "cell crossing": (_crossing, (fd, idd, sim.fp, sim.grid, order)),
        }
        out = []
        for name, (fn, args) in parts.items():
            fn(1, *args)
            best = np.inf
            for _ in range(5):
                cpu = time.perf_counter()
                fn(reps, *args)
                best = min(best, time.perf_counter() - cpu)
            out.append(f"{name} {best / (reps * fd.shape[0]) * 1e9:.0f} ns")
        print(f"  {box:>12} (frozen state, best of 5): " + ", ".join(out))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gamma", type=float, default=0.58, help="driving (0.58)")
    parser.add_argument("--rounds", type=int, default=30, help="rounds (30)")
    parser.add_argument("--chunk", type=float, default=1e5, help="collisions a chunk (1e5)")
    parser.add_argument("--warm-up", type=float, default=2e5, help="collisions first (2e5)")
    parser.add_argument("--kernels", action="store_true", help="also the parts' costs")
    args = parser.parse_args()
    rotation(args.gamma, args.rounds, int(args.chunk), int(args.warm_up))
    if args.kernels:
        kernels(args.gamma, int(args.warm_up))


if __name__ == "__main__":
    main()
