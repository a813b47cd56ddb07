"""Cost of one checkpoint against the length of the run already in the file.

An append-only run file (``granular_clock.io.appender``) commits only the rows
made since the last checkpoint and the engine state, so the cost of a checkpoint
should not grow with the samples already written.  This script builds the default
system's run file, fills it to 1,000 and then to 100,000 samples (rows sampled
from the same state: only their number matters here), and times checkpoints that
each add ``--rows`` new samples; for comparison it times the whole-file rewrite
(``write_run``) that earlier versions made at every checkpoint.

    .venv/bin/python benchmarks/checkpoint.py            # about 1 minute
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from granular_clock.config import SimulationConfig
from granular_clock.io import write_run
from granular_clock.md.run import Run


def fill(run: Run, n: int) -> None:
    for _ in range(n):
        run.sampler.act(run)


def timed_checkpoints(run: Run, rows: int, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        fill(run, rows)
        start = time.perf_counter()
        run.checkpoint()
        out.append(time.perf_counter() - start)
    return out


def rewrite_seconds(run: Run, path: Path) -> float:
    sim = run.sim
    rows = run.sampler.drain(run._shapes)
    start = time.perf_counter()
    write_run(path, config=run.config, timeseries={**rows, "event_kinds": list(
        sim.event_counts)}, final={**sim.final_arrays(), "t": sim.time},
        checkpoint=sim.state_dict(), checkpoint_meta={"next_sample": 0, "next_snapshot": 0})
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=100, help="new samples per checkpoint")
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(SimulationConfig(gamma=0.58, duration=10.0), out=Path(tmp) / "run.h5",
                  handle_signals=False)
        run._start()
        print(f"{'samples in file':>16} {'checkpoint (ms), median':>24} {'min':>8} {'max':>8}"
              f" {'whole-file rewrite (ms)':>24}")
        for size in (1_000, 100_000):
            fill(run, size - run._writer.n_samples - run.sampler.pending)
            run.checkpoint()
            at = run._writer.n_samples
            costs = [1e3 * c for c in timed_checkpoints(run, args.rows, args.repeats)]
            # the old way: the whole time series rewritten (same number of rows)
            probe = Run(SimulationConfig(gamma=0.58, duration=10.0), handle_signals=False)
            probe._start()
            fill(probe, at)
            rewrite = 1e3 * rewrite_seconds(probe, Path(tmp) / "rewrite.h5")
            print(f"{at:>16,} {statistics.median(costs):>24.2f} "
                  f"{min(costs):>8.2f} {max(costs):>8.2f} {rewrite:>24.1f}")
        run._writer.close()


if __name__ == "__main__":
    main()
