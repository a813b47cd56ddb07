"""The size-ratio search (docs/ratio.md): ``gamma`` sweeps of the paper's 500 + 100
discs at size ratios 8, 6 and 4 in the boxes of
``granular_clock.analysis.ratio_search.BOXES``, two seeds a point, and the regime
map ``docs/figures/ratio_search.png`` with its table ``ratio_search.md``.

    python studies/ratio_search.py --out runs/ratio [--scheduler tcp://127.0.0.1:8786]

Complete run files in ``--out`` are read, not run again (an interrupted search
resumes); ``--read`` only draws what is there.
"""

from __future__ import annotations

import argparse
import json

from _common import FIGURES

from granular_clock.analysis.ratio_search import (
    BOXES,
    GAMMAS,
    plot_search,
    read_search,
    run_search,
    search_table,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="runs/ratio", help="folder of the sweeps")
    parser.add_argument("--scheduler", default=None, help="a Dask scheduler address")
    parser.add_argument("--workers", type=int, default=None, help="local processes")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--duration", type=float, default=40000.0)
    parser.add_argument("--read", action="store_true", help="draw the sweeps already there")
    args = parser.parse_args()
    if args.read:
        results = read_search(args.out)
    else:
        results = run_search(args.out, seeds=args.seeds, duration=args.duration,
                             scheduler=args.scheduler, max_workers=args.workers,
                             progress=True)
    plot_search(results, FIGURES / "ratio_search.png")
    table = search_table(results)
    (FIGURES / "ratio_search.md").write_text(table + "\n")
    (FIGURES / "ratio_search.json").write_text(json.dumps(
        {"boxes": [{"name": b.name, "size_ratio": b.size_ratio, "W": b.W,
                    "coverage": b.coverage, "rows": rows} for b, rows in results],
         "gammas": list(GAMMAS), "all_boxes": [b.name for b in BOXES]},
        indent=1, default=str) + "\n")
    print(table)


if __name__ == "__main__":
    main()
