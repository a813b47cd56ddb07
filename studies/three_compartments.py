"""Study (c): three compartments, one species -- the driving swept down, then up:
is the clustering transition hysteretic? (answers in docs/studies.md)

One species of ``N`` discs (diameter 1, ``alpha`` below) in a box ``W x H`` with
two full-height walls at ``W/3`` and ``2W/3``, each with a window from ``h0`` to
``h0 + w0``, on the thermal floor.  ``gamma`` steps down through ``GAMMAS`` and
back up, each step continuing from the state the previous one left (one
trajectory, as in an experiment that turns the shaking down and up); per step the
share of the fullest compartment ``max_c n_c`` averaged over the step's second
half (1/3: evenly spread, 1: everything in one compartment) and which
compartment that is.  Writes ``docs/figures/study_three_compartments.png`` and
``.json``.

    nice -n 5 .venv/bin/python studies/three_compartments.py
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from _common import FIGURES, record, restarted, write_json  # noqa: E402
from _figures import three_compartments_figure  # noqa: E402

from granular_clock.config import Partition, SimulationConfig, Species  # noqa: E402
from granular_clock.md.simulation import Simulation  # noqa: E402

N, W, H = 450, 90.0, 100.0
H0, W0 = 15.0, 4.0
ALPHA = 0.8
GAMMAS = (1.5, 1.0, 0.85, 0.7, 0.6, 0.5, 0.35, 0.2, 0.12)


def three_config(gamma: float, seed: int = 0) -> SimulationConfig:
    walls = tuple(p for x in (W / 3, 2 * W / 3)
                  for p in (Partition(x, 0.0, H0), Partition(x, H0 + W0, H)))
    return SimulationConfig(species=(Species("disc", N, 1.0),), W=W, H=H, partitions=walls,
                            gamma=gamma, alpha=ALPHA, initial="random", seed=seed,
                            duration=1e9, sample_interval=5.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=float, default=2000.0, help="time units per step")
    args = parser.parse_args()
    sweep = [("down", g) for g in GAMMAS] + [("up", g) for g in GAMMAS[-2::-1]]
    sim = None
    rows = []
    t_all, occ_all = [], []
    for direction, gamma in sweep:
        config = three_config(gamma)
        sim = Simulation(config) if sim is None else restarted(sim, config)
        rec = record(sim, args.step, config.sample_interval)
        occ = rec["occupancy"][:, 0, :]
        half = rec["t"] >= rec["t"][0] + args.step / 2
        share = occ[half].max(axis=1)
        fullest = np.bincount(occ[half].argmax(axis=1), minlength=3)
        rows.append({"direction": direction, "gamma": gamma,
                     "fullest_share": float(np.mean(share)),
                     "fullest_share_std": float(np.std(share)),
                     "fullest_compartment": int(np.argmax(fullest)),
                     "occupancy_mean": occ[half].mean(axis=0).tolist(),
                     "collisions": int(rec["collisions"]),
                     "cpu_seconds": float(rec["cpu_seconds"])})
        t_all.append(rec["t"])
        occ_all.append(occ)
        print(rows[-1], flush=True)
    fig = three_compartments_figure(rows, np.concatenate(t_all), np.concatenate(occ_all), N=N,
                                    windows=(H0, H0 + W0), alpha=ALPHA)
    FIGURES.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURES / "study_three_compartments.png", dpi=110)
    write_json(FIGURES / "study_three_compartments.json", {
        "N": N, "W": W, "H": H, "windows": [H0, H0 + W0], "alpha": ALPHA,
        "step": args.step, "rows": rows})


if __name__ == "__main__":
    main()
