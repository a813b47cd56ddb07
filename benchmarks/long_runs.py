"""Long no-overlap runs: 1e8 collisions at low driving for each floor and a windowed box.

A check, not a test (about a minute or more of CPU per 1e7 collisions): each case
runs the default mixture (500 small + 100 big discs, size ratio 8, W = 200,
H = 185) for ``--collisions`` disc--disc collisions and, at ``--stops`` evenly
spaced stops, measures the worst violation of the hard-core constraints
(:meth:`Simulation.geometry_violations`, in units of ``sigma1``): the deepest
overlap of two discs, the farthest a disc pokes through a side wall, the ceiling
or the floor (where the floor is at that moment), and the deepest overlap of a
disc with a partition segment.  A case passes if all three stay below ``1e-9``
(the margin of the brute-force contact tests: far above round-off, far below
what a missed contact makes).

The cases (``--case``):

``thermal``
    the paper's box (one partition, ``H/2`` high) on the thermal floor at
    ``gamma = 0.1`` (a sixth of the paper's 0.58): both species in a dense bed on
    the floor.
``elastic``
    an elastic floor with elastic discs (``alpha = 1``), started at the
    temperature of ``gamma = 0.1``: with ``alpha < 1`` nothing feeds the gas and it
    collapses onto the floor within a few thousand collisions (the TC model then
    turns it into an elastic resting bed: ``tests/md/test_hard_core_in_collapse.py``
    checks that state), so the meaningful long run of this floor is the
    conservative gas (big discs in a dense bed, small ones a barometric atmosphere
    above it); its energy is
    reported too (it is conserved up to the ``v_min`` rule of resting contacts).
``vibrating``
    the paper's box on a vibrating floor at low driving, ``a = 0.5``, ``f = 0.32``
    (``Gamma = 2.0``, ``S = 1.0``), plate restitution 0.9: a dense bed that the
    plate barely lifts, with discs chattering on and resting on the plate.
``k3-window``
    three compartments, both partitions full-height walls with a window from
    ``y = 10`` to ``20`` (big discs, diameter 8, pass), on the thermal floor at
    ``gamma = 0.1``: the dense bed flows through the windows past four corners.

Usage::

    nice -n 5 .venv/bin/python benchmarks/long_runs.py                 # all, 1e8 each
    .venv/bin/python benchmarks/long_runs.py --case vibrating --collisions 1e6

Prints one line per case (and ``--json FILE`` writes them); asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from granular_clock.config import Partition, SimulationConfig
from granular_clock.md.simulation import Simulation

LIMIT = 1e-9
CASES = ("thermal", "elastic", "vibrating", "k3-window")


def case_config(case: str) -> SimulationConfig:
    """The configuration of one case (see the module docstring)."""
    base = SimulationConfig(duration=None, collisions=10**8, gamma=0.1, seed=11)
    if case == "thermal":
        return base
    if case == "elastic":
        return base.replace(floor="elastic", alpha=1.0,
                            initial_velocity_temperature=base.T_G)
    if case == "vibrating":
        return base.replace(floor="vibrating", floor_amplitude=0.5, floor_frequency=0.32,
                            floor_restitution=0.9)
    if case == "k3-window":
        parts = []
        for k in (1, 2):
            x = base.W * k / 3
            parts += [Partition(x, 0.0, 10.0), Partition(x, 20.0, base.H)]
        return base.replace(partitions=tuple(parts), initial="random")
    raise ValueError(f"case must be one of {CASES}, got {case!r}")


def energy(sim: Simulation) -> float:
    """Kinetic plus potential energy of the discs now (``m g y`` from ``y = 0``)."""
    snap = sim.snapshot()
    return float(np.sum(0.5 * sim.mass * (snap["vx"] ** 2 + snap["vy"] ** 2)
                        + sim.mass * sim.config.g * snap["y"]))


def run_case(case: str, collisions: int, stops: int) -> dict:
    """Run one case with ``stops`` checks; the worst violations and the run's size."""
    sim = Simulation(case_config(case))
    e0 = energy(sim)
    worst = {"overlap": -math.inf, "outside": -math.inf, "partition": -math.inf}
    start = time.perf_counter()
    cpu = time.process_time()
    for k in range(1, stops + 1):
        sim.advance(math.inf, max_collisions=collisions * k // stops)
        for key, value in sim.geometry_violations().items():
            worst[key] = max(worst[key], value)
    cpu = time.process_time() - cpu
    row = {
        "case": case,
        "collisions": sim.collisions,
        "stops": stops,
        "simulated_time": sim.time,
        "cpu_seconds": cpu,
        "wall_seconds": time.perf_counter() - start,
        "worst": worst,
        "passed": all(v < LIMIT for v in worst.values()),
        "events": sim.event_counts,
        "energy_start": e0,
        "energy_end": energy(sim),
    }
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=CASES + ("all",), default="all")
    parser.add_argument("--collisions", type=float, default=1e8)
    parser.add_argument("--stops", type=int, default=400)
    parser.add_argument("--json", default=None, help="write the rows to this file")
    args = parser.parse_args()
    cases = CASES if args.case == "all" else (args.case,)
    rows = []
    for case in cases:
        row = run_case(case, int(args.collisions), args.stops)
        rows.append(row)
        w = row["worst"]
        print(f"{case:>10}: {row['collisions']:.3g} collisions, t = {row['simulated_time']:.4g}, "
              f"{row['cpu_seconds']:.0f} CPU s; worst over {row['stops']} stops: overlap "
              f"{w['overlap']:.3g}, outside {w['outside']:.3g}, partition {w['partition']:.3g}"
              f" -> {'ok' if row['passed'] else 'VIOLATION'}; energy {row['energy_start']:.6g}"
              f" -> {row['energy_end']:.6g}; events {row['events']}", flush=True)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
