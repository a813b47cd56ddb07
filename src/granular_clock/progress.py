"""Progress of a run, in a notebook or a terminal:
[`ProgressBar`][granular_clock.progress.ProgressBar].

``tqdm.auto`` picks the notebook widget in Jupyter (when ``ipywidgets`` is
installed) and the text bar elsewhere, so the same code shows a bar in both::

    from granular_clock import ProgressBar, SimulationConfig, simulate
    config = SimulationConfig(duration=2000.0)
    with ProgressBar(config) as bar:
        result = simulate(config, out="run.h5", progress=bar)
"""

from __future__ import annotations

import time
from typing import Any


class ProgressBar:
    """A ``tqdm.auto`` bar over simulated time (or collisions), with collisions/s.

    Pass it as ``progress=`` to [`granular_clock.simulate`][granular_clock.md.run.simulate]; it is
    called as ``bar(t, collisions)`` after each call into the compiled loop.

    Parameters
    ----------
    config : SimulationConfig
        The run's configuration: the bar counts simulated time up to
        ``config.duration`` (in ``sqrt(sigma1/g)``), or collisions up to
        ``config.collisions`` when the run has no duration.
    start_time, start_collisions : float, int
        Where a resumed run starts (its saved state), so that the rate and the
        ETA count this session's work only.
    **tqdm_args
        More keyword arguments for ``tqdm.auto.tqdm`` (``leave``, ``desc``, ...).
    """

    def __init__(self, config: Any, start_time: float = 0.0, start_collisions: int = 0,
                 **tqdm_args: Any) -> None:
        from tqdm.auto import tqdm

        self.by_time = config.duration is not None
        total = config.duration if self.by_time else config.collisions
        options: dict[str, Any] = {
            "total": total,
            "unit": "t" if self.by_time else "coll",
            "initial": start_time if self.by_time else start_collisions,
            "unit_scale": not self.by_time,
            "dynamic_ncols": True,
            "bar_format": "{l_bar}{bar}| {n:.0f}/{total:.0f} [{elapsed}<{remaining}{postfix}]",
        }
        options.update(tqdm_args)
        self.bar = tqdm(**options)
        self.last_collisions = start_collisions
        self.last_wall = time.perf_counter()

    def __call__(self, t: float, collisions: int) -> None:
        now = time.perf_counter()
        if now - self.last_wall > 0.5:
            rate = (collisions - self.last_collisions) / (now - self.last_wall)
            self.bar.set_postfix_str(f"{rate:,.0f} coll/s, {collisions:,} coll", refresh=False)
            self.last_collisions = collisions
            self.last_wall = now
        value = t if self.by_time else collisions
        self.bar.update(value - self.bar.n)

    def close(self) -> None:
        """Close the bar (it stays on screen)."""
        self.bar.close()

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
