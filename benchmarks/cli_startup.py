"""Wall time of ``granular-clock --version``, ``--help`` and a command's ``--help``.

Each is run ``--repeat`` times in a fresh interpreter (``python -m granular_clock``,
what the ``granular-clock`` script runs); the median and the range are printed
beside the target of 0.3 s for ``--version`` and ``--help``.  What keeps them fast:
the command line lists its commands from ``granular_clock.cli.COMMANDS`` and
imports a command's module only when that command runs
(``tests/test_cli_startup.py`` checks the imports; this script the seconds).

    .venv/bin/python benchmarks/cli_startup.py
    .venv/bin/python benchmarks/cli_startup.py --repeat 20 --json
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

TARGET = 0.3
CASES = (["--version"], ["--help"], ["info", "--help"], ["simulate", "--help"])


def wall(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "granular_clock", *argv], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = {}
    bare = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        bare.append(time.perf_counter() - start)
    rows["python -c pass"] = bare
    for case in CASES:
        wall(case)  # the first run fills the file cache and the .pyc files
        rows["granular-clock " + " ".join(case)] = [wall(case) for _ in range(args.repeat)]
    if args.json:
        print(json.dumps({k: {"median": statistics.median(v), "min": min(v), "max": max(v)}
                          for k, v in rows.items()}, indent=2))
        return 0
    print(f"{'command':36s} {'median':>8s} {'min':>8s} {'max':>8s}")
    for name, times in rows.items():
        print(f"{name:36s} {statistics.median(times):8.3f} {min(times):8.3f} {max(times):8.3f}")
    for name in ("granular-clock --version", "granular-clock --help"):
        median = statistics.median(rows[name])
        print(f"{name}: {median:.3f} s, target {TARGET} s: "
              f"{'met' if median < TARGET else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
