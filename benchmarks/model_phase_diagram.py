"""Time the 100 x 100 (R, A) phase diagram of the model at lam = 0.1 (prints seconds).

Run: ``.venv/bin/python benchmarks/model_phase_diagram.py``.  The first call
compiles the numba kernel (cached on disk); the timed call is the second.
"""

from __future__ import annotations

import time

from granular_clock.model.phase_diagram import phase_diagram


def main() -> None:
    phase_diagram(n_R=4, n_A=4, t_end=10.0, window=5.0)  # compile / load the cache
    start = time.perf_counter()
    diagram = phase_diagram(n_R=100, n_A=100)
    elapsed = time.perf_counter() - start
    print(f"phase diagram 100x100: {elapsed:.2f} s; fractions {diagram.fractions()}")


if __name__ == "__main__":
    main()
