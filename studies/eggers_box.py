"""Study (b): Eggers's box -- one species, a full-height wall with a hole -- and
the symmetry breaking as the driving falls (answers in docs/studies.md).

One species of ``N`` discs (diameter 1, ``alpha`` below), a box ``W x H`` split
at ``W/2`` by a wall from the floor to the ceiling with a hole from ``h0`` to
``h0 + w0``, on the thermal floor at ``gamma`` (``T_G = gamma m g H``).  For each
``gamma`` an independent run from the random (symmetric) start; the order
parameter is ``epsilon = <|n_L - 1/2|>`` over the second half of the run
(``n_L`` the fraction in the left half), against ``1 / (2 sqrt(N))``-size
fluctuations of a symmetric state.  Writes
``docs/figures/study_eggers_box.png`` and ``.json``.

    nice -n 5 .venv/bin/python studies/eggers_box.py
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from _common import FIGURES, record, write_json  # noqa: E402
from _figures import eggers_figure  # noqa: E402

from granular_clock.config import Partition, SimulationConfig, Species  # noqa: E402
from granular_clock.md.simulation import Simulation  # noqa: E402

N, W, H = 300, 60.0, 100.0
H0, W0 = 15.0, 4.0
ALPHA = 0.8
GAMMAS = (1.5, 1.0, 0.85, 0.7, 0.6, 0.5, 0.35, 0.2, 0.12)


def eggers_config(gamma: float, seed: int = 0) -> SimulationConfig:
    wall = (Partition(W / 2, 0.0, H0), Partition(W / 2, H0 + W0, H))
    return SimulationConfig(species=(Species("disc", N, 1.0),), W=W, H=H, partitions=wall,
                            gamma=gamma, alpha=ALPHA, initial="random", seed=seed,
                            duration=1e9, sample_interval=5.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4000.0)
    args = parser.parse_args()
    rows = []
    traces = {}
    for gamma in GAMMAS:
        config = eggers_config(gamma)
        rec = record(Simulation(config), args.duration, config.sample_interval)
        n_l = rec["occupancy"][:, 0, 0]
        half = rec["t"] >= rec["t"][0] + args.duration / 2
        eps = float(np.mean(np.abs(n_l[half] - 0.5)))
        rows.append({"gamma": gamma, "epsilon": eps,
                     "n_left_mean": float(np.mean(n_l[half])),
                     "n_left_std": float(np.std(n_l[half])),
                     "collisions": int(rec["collisions"]),
                     "cpu_seconds": float(rec["cpu_seconds"])})
        traces[gamma] = (rec["t"], n_l)
        print(rows[-1], flush=True)
    fig = eggers_figure(rows, {g: traces[g] for g in GAMMAS[::2]}, N=N, hole=(H0, H0 + W0),
                        alpha=ALPHA)
    FIGURES.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURES / "study_eggers_box.png", dpi=110)
    write_json(FIGURES / "study_eggers_box.json", {
        "N": N, "W": W, "H": H, "hole": [H0, H0 + W0], "alpha": ALPHA,
        "duration": args.duration, "rows": rows})


if __name__ == "__main__":
    main()
