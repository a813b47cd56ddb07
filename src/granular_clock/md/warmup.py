"""``granular-clock warmup``: compile the engine into numba's cache ahead of a run.

The kernels are ``@numba.njit(cache=True)``: the first run on a machine (or after an upgrade, or an
edit of the sources) compiles them, about a minute, and later runs load them from numba's cache in a
second or two. This module

- tells whether that cache is warm without compiling anything
  ([`engine_cache_is_warm`][granular_clock.md.warmup.engine_cache_is_warm]: the index file numba
  keeps beside the machine code of the event loop ``md/engine.py:run_events`` exists and was written
  for the present source file),
- prints the one-line notice of a cold cache before a run compiles
  ([`notice_if_cold`][granular_clock.md.warmup.notice_if_cold], called by
  ``granular-clock simulate`` and ``sweep``),
- gives the command line's default cache folder
  ([`default_cache_dir`][granular_clock.md.warmup.default_cache_dir]:
  ``<venv>/numba-cache/<hash of the package's sources>``, the folder the Makefile exports as
  ``NUMBA_CACHE_DIR``, so that ``make warmup``'s cache is the one a plain ``granular-clock`` run
  uses; ``docs/install.md``),
- and registers ``granular-clock warmup``, which runs two tiny simulations (a
  fixed floor and a vibrating one: the two specialisations of the compiled loop) and a short
  integration of the model, deterministic and noisy, so that every kernel a command calls is in the
  cache. ``--check`` only says whether the cache is warm (exit status 0) or cold (1), and where it
  is.

Importing this module loads neither numba nor numpy.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time
from pathlib import Path
from typing import IO, Any

#: The notice printed before a run compiles the kernels.
NOTICE = ("granular-clock: compiling the engine, first run only, about a minute "
          "(`granular-clock warmup` does it ahead)")


def source_hash(package_dir: str | Path | None = None) -> str:
    """The first 12 hex digits of the SHA-1 of every ``.py`` file of the package,
    concatenated in byte order of their paths: what the Makefile's ``SRC_HASH``
    computes (``cat $(find src -name '*.py' | LC_ALL=C sort) | sha1sum``)."""
    root = Path(package_dir) if package_dir is not None else Path(__file__).resolve().parents[1]
    files = sorted(root.rglob("*.py"), key=lambda p: p.relative_to(root).as_posix().encode())
    digest = hashlib.sha1()
    for path in files:
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def default_cache_dir() -> Path | None:
    """``<venv>/numba-cache/<source hash>`` when Python runs in a virtual environment
    whose folder is writable, else ``None`` (numba's own default applies)."""
    prefix = Path(sys.prefix)
    if sys.prefix == sys.base_prefix or not os.access(prefix, os.W_OK):
        return None
    return prefix / "numba-cache" / source_hash()


def set_default_cache_dir() -> None:
    """Set ``NUMBA_CACHE_DIR`` to [`default_cache_dir`][granular_clock.md.warmup.default_cache_dir]
    if it is unset and numba is not imported yet (numba reads it once, at its import). Called by the
    command line only: importing the package sets nothing."""
    if "NUMBA_CACHE_DIR" in os.environ or "numba" in sys.modules:
        return
    folder = default_cache_dir()
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(folder)


def _dispatchers() -> list[Any]:
    from granular_clock.md import engine

    return [engine.run_events]


def engine_cache_is_warm() -> bool:
    """Whether numba's cache holds the compiled event loop for the present sources
    (imports numba, compiles nothing)."""
    try:
        return all(bool(d._cache._cache_file._load_index()) for d in _dispatchers())
    except Exception:  # numba's internals moved: say warm, print no notice
        return True


def cache_folder() -> str:
    """Where numba keeps the event loop's compiled code."""
    try:
        return str(_dispatchers()[0]._cache._cache_path)
    except Exception:  # pragma: no cover - numba's internals moved
        return os.environ.get("NUMBA_CACHE_DIR", "numba's default cache")


def notice_if_cold(stream: IO[str] | None = None) -> bool:
    """Print [`NOTICE`][granular_clock.md.warmup.NOTICE] on ``stream`` (stderr) if the cache is
    cold; returns
    whether it was."""
    if engine_cache_is_warm():
        return False
    print(NOTICE, file=stream if stream is not None else sys.stderr, flush=True)
    return True


#: Where ``announce`` prints the notice (``None``: nowhere; set by ``announce_to``).
_announce_stream: IO[str] | None = None


def announce_to(stream: IO[str] | None) -> None:
    """Have the next call into the compiled engine print ``NOTICE`` on ``stream``
    first if numba's cache is cold (once).  ``granular-clock simulate`` sets it to
    stderr; a library user sees nothing unless they set it."""
    global _announce_stream
    _announce_stream = stream


def announce() -> None:
    """Called by ``granular_clock.md.simulation.Simulation`` before it calls a
    kernel: the notice of a cold cache, once, where ``announce_to`` said (so it
    comes after every check that can refuse the run, right before compiling)."""
    global _announce_stream
    if _announce_stream is None:
        return
    stream, _announce_stream = _announce_stream, None
    notice_if_cold(stream)


def warm_up() -> None:
    """Compile (or load) every kernel a run and the model commands call."""
    from granular_clock.config import SimulationConfig, Species
    from granular_clock.md.run import simulate
    from granular_clock.model.equations import ModelParams
    from granular_clock.model.integrate import simulate_model

    small = (Species("small", 30, 1.0), Species("big", 6, 2.0))
    for floor in ({}, {"floor": "vibrating", "floor_amplitude": 0.4, "floor_frequency": 0.6,
                       "floor_restitution": 0.9}):
        config = SimulationConfig(species=small, W=20.0, H=20.0, collisions=200,
                                  sample_interval=0.5, **floor)
        simulate(config, handle_signals=False)
    params = ModelParams(1.67, 3.0, 0.1)
    simulate_model(params, 2.0, dt_sample=0.5)
    simulate_model(params, 2.0, dt_sample=0.5, D=1e-4, seed=0)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "warmup",
        help="compile the engine's kernels into numba's cache (first run only, about a "
             "minute)",
        description=(
            "Compile the engine's kernels (and the model's) into numba's cache, so that "
            "the first run starts at once. `make run` and `make test` call it; its cache "
            "is the one a plain granular-clock run uses (docs/install.md)."
        ),
    )
    p.add_argument("--check", action="store_true",
                   help="compile nothing: say whether the cache is warm (exit 0) or cold "
                   "(exit 1), and where it is")
    p.set_defaults(handler=warmup_command)


def warmup_command(args: argparse.Namespace) -> int:
    warm = engine_cache_is_warm()
    if args.check:
        print(f"numba cache {'warm' if warm else 'cold'}: {cache_folder()}")
        return 0 if warm else 1
    if not warm:
        print(NOTICE.replace(" (`granular-clock warmup` does it ahead)", ""),
              file=sys.stderr, flush=True)
    start = time.perf_counter()
    warm_up()
    print(f"numba cache {'loaded' if warm else 'written'} in {time.perf_counter() - start:.1f} s: "
          f"{cache_folder()}")
    return 0
