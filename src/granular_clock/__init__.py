"""granular_clock: simulate, analyse and explain the granular clock.

The package follows Lambiotte, Salazar & Brenig, *From particle segregation to the
granular clock*: an event-driven simulation of a binary mixture of inelastic hard
discs (:mod:`granular_clock.md`), the four-variable empirical model
(:mod:`granular_clock.model`), signal analysis (:mod:`granular_clock.analysis`),
files (:mod:`granular_clock.io`) and figures (:mod:`granular_clock.plots`).

Units throughout: lengths in small-disc diameters ``sigma1``, masses in ``m``,
gravity ``g = 1``, so times are in ``sqrt(sigma1 / g)`` and energies in
``m g sigma1``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


def _numba_cache_dir() -> None:
    """Point numba's on-disk cache at a folder keyed by the source content.

    ``cache=True`` does not notice edits to a kernel's callees in other files, so
    stale machine code could survive an edit.  Keying the cache folder on a hash
    of the ``md`` sources makes every edit a fresh cache.  A user-set
    ``NUMBA_CACHE_DIR`` (the Makefile sets one) is respected.
    """
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    here = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(here.rglob("*.py")):
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    os.environ["NUMBA_CACHE_DIR"] = str(
        base / "granular_clock" / "numba" / digest.hexdigest()[:12]
    )


_numba_cache_dir()

__all__ = ["__version__"]
