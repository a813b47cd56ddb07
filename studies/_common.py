"""Helpers of the studies: run a :class:`Simulation` sample by sample and record
what the studies compare (not part of the package; see docs/studies.md)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from granular_clock.md.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

#: thickness of the layer above the floor whose discs give the floor temperature
FLOOR_LAYER = 5.0


def floor_temperature(sim: Simulation, layer: float = FLOOR_LAYER) -> float:
    """Granular temperature ``<m |v|^2> / 2`` (in ``m g sigma1``) of the discs whose
    centres are within ``layer`` (``sigma1``) of the floor's top (its highest point
    ``a`` for a vibrating floor, 0 otherwise) plus their radius; NaN if none."""
    snap = sim.snapshot()
    top = sim.config.floor_amplitude if sim.config.floor == "vibrating" else 0.0
    near = snap["y"] - sim.radius - top < layer
    if not np.any(near):
        return float("nan")
    e = 0.5 * sim.mass * (snap["vx"] ** 2 + snap["vy"] ** 2)
    return float(np.mean(e[near]))


def record(sim: Simulation, duration: float, dt: float) -> dict[str, np.ndarray]:
    """Advance ``sim`` by ``duration`` in steps of ``dt``; per step the time,
    ``occupancy`` [S, K], ``temperature`` [S], ``mean_height`` [S, K] and the
    floor temperature.  Also the CPU seconds and collisions used."""
    rows: dict[str, list] = {"t": [], "occupancy": [], "temperature": [], "mean_height": [],
                             "floor_temperature": []}
    cpu = time.process_time()
    c0 = sim.collisions
    t_end = sim.time + duration
    steps = int(round(duration / dt))
    for k in range(1, steps + 1):
        sim.advance(min(sim.time + dt, t_end) if k < steps else t_end)
        obs = sim.observe()
        rows["t"].append(sim.time)
        rows["occupancy"].append(obs["occupancy"])
        rows["temperature"].append(obs["temperature"])
        rows["mean_height"].append(obs["mean_height"])
        rows["floor_temperature"].append(floor_temperature(sim))
    out = {k: np.asarray(v) for k, v in rows.items()}
    out["cpu_seconds"] = np.asarray(time.process_time() - cpu)
    out["collisions"] = np.asarray(sim.collisions - c0)
    return out


def restarted(sim: Simulation, config) -> Simulation:
    """A simulation of ``config`` (the same discs and box, another driving)
    continuing from ``sim``'s present state."""
    return Simulation(config, state=sim.state_dict())


def write_json(path: Path, data) -> None:
    """Write ``data`` (numbers, lists, dicts; NaN as null) as JSON."""

    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, np.ndarray):
            return clean(v.tolist())
        if isinstance(v, (float, np.floating)):
            return None if not np.isfinite(v) else float(v)
        if isinstance(v, np.integer):
            return int(v)
        return v

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(clean(data), indent=1) + "\n")
