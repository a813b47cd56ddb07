"""Trajectory evidence: one hash per reference system after a fixed run.

A change that should not alter the physics must leave every hash printed here
bit for bit the same; a change that must reorder events (at round-off) gets new
reference hashes in the same commit, with the reason and a statistical check
that the physics did not move (``docs/testing.md``, "Trajectory evidence").

The reference systems (fixed here, not by flags, so that two commits compare):

- ``default``: ``SimulationConfig()`` -- the paper's mixture (500 small + 100 big
  discs, size ratio 8, W = 200, H = 185, gamma = 0.58, alpha = 0.95), two
  compartments, thermal floor, segregated start;
- ``five-windows``: the same discs in five compartments, each of the four
  partitions (``x = 40, 80, 120, 160``) a full-height wall with a window from
  ``y = 60`` to ``75``;
- ``vibrating``: the default box on a vibrating floor, ``a = 0.329``, ``f = 3``,
  plate restitution 1;
- ``vibrating-k3-window``: three compartments (partitions at ``x = W/3, 2W/3``,
  each with a window from ``y = 40`` to ``60``) on that vibrating floor.

Each runs from seed 0 for ``COLLISIONS`` = 1e6 disc--disc collisions.  What is
hashed (SHA-256, in this order, each array as little-endian bytes of its saved
dtype, discs in the order the user sees them): the per-disc ``x, y, vx, vy,
t_local`` (positions and velocities at each disc's own time: flights are lazy),
the per-disc ``species`` and ``counter`` (its count of velocity changes), the
clock, the event counts by kind and the engine's random state.  The internal
layout of the state (packing, cell links, the queue) is not hashed: a
restructuring may change it without changing the trajectory.

Usage::

    python benchmarks/trajectory_hashes.py            # all four systems
    python benchmarks/trajectory_hashes.py --only default vibrating
    python benchmarks/trajectory_hashes.py --json     # machine-readable
    python benchmarks/trajectory_hashes.py --check benchmarks/trajectory_hashes.json

``--check FILE`` compares with hashes stored by ``--json`` and exits 1 on any
difference.  Not a test: a few tens of seconds of engine time.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time

import numpy as np

from granular_clock.config import Partition, SimulationConfig

COLLISIONS = 1_000_000
SEED = 0

FDISC_HASHED = ("x", "y", "vx", "vy", "t_local")
IDISC_HASHED = ("species", "counter")


def reference_systems() -> dict[str, SimulationConfig]:
    """The four reference systems, each run for ``COLLISIONS`` collisions."""
    base = SimulationConfig(seed=SEED, duration=None, collisions=COLLISIONS)
    five = tuple(
        p
        for k in range(1, 5)
        for p in (Partition(base.W * k / 5, 0.0, 60.0), Partition(base.W * k / 5, 75.0, base.H))
    )
    vib = {"floor": "vibrating", "floor_amplitude": 0.329, "floor_frequency": 3.0,
           "floor_restitution": 1.0}
    k3 = tuple(
        p
        for k in (1, 2)
        for p in (Partition(base.W * k / 3, 0.0, 40.0), Partition(base.W * k / 3, 60.0, base.H))
    )
    return {
        "default": base,
        "five-windows": base.replace(partitions=five),
        "vibrating": base.replace(**vib),
        "vibrating-k3-window": base.replace(partitions=k3, **vib),
    }


def state_hash(state: dict[str, np.ndarray]) -> str:
    """SHA-256 of a saved state's trajectory-defining arrays (see the module doc)."""
    from granular_clock.md.layout import FDISC_NAMES, IDISC_NAMES

    h = hashlib.sha256()

    def put(a: np.ndarray) -> None:
        a = np.ascontiguousarray(a)
        h.update(a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes())

    for name in FDISC_HASHED:
        put(state["fdisc"][:, FDISC_NAMES.index(name)])
    for name in IDISC_HASHED:
        put(state["idisc"][:, IDISC_NAMES.index(name)])
    for name in ("clock", "counts", "rng"):
        put(state[name])
    return h.hexdigest()


def run_system(config: SimulationConfig) -> dict:
    from granular_clock.md.simulation import Simulation

    sim = Simulation(config)
    start = time.perf_counter()
    sim.advance(np.inf, max_collisions=config.collisions)
    wall = time.perf_counter() - start
    return {"hash": state_hash(sim.state_dict()), "t": sim.time,
            "collisions": sim.collisions, "events": sim.event_counts, "wall_seconds": wall}


def main(argv: list[str] | None = None) -> int:
    systems = reference_systems()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", choices=sorted(systems), help="systems to run")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--check", metavar="FILE", help="compare with stored hashes")
    args = parser.parse_args(argv)
    names = args.only or list(systems)
    out = {}
    for name in names:
        out[name] = run_system(systems[name])
        if not args.json:
            r = out[name]
            print(f"{name:20s} {r['hash']}  (t = {r['t']:.6f}, {r['wall_seconds']:.1f} s)",
                  flush=True)
    if args.json:
        print(json.dumps({k: v["hash"] for k, v in out.items()}, indent=2))
    if args.check:
        with open(args.check) as f:
            ref = json.load(f)
        bad = [k for k in names if ref.get(k) != out[k]["hash"]]
        for k in bad:
            print(f"DIFFERENT: {k}: {out[k]['hash']} (reference {ref.get(k)})", file=sys.stderr)
        if bad:
            return 1
        print(f"all {len(names)} hashes match {args.check}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
