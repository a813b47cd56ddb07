"""Mutation harness: does each physics test catch the bug it exists for?

Every mutant of ``mutation/mutants/*.toml`` is one deliberate bug: an exact piece
of text in one source file and what replaces it.  For each mutant this script
copies ``src/``, ``tests/`` and ``pyproject.toml`` into a fresh temporary folder,
applies the bug there (the checkout is never touched), and runs the tests the
mutant names with the project's ``.venv`` interpreter, the copy's ``src`` first on
``PYTHONPATH`` and a numba cache of its own (so no compiled code of the real
sources is reused).  It prints a table: mutant, tests run, killed or survived,
the first failing test, time.

Outcomes:

``killed``
    pytest reported a failure (exit status 1): the tests caught the bug.
``killed (timeout)``
    the tests did not finish within ``--timeout`` seconds (a mutant that makes the
    engine loop for ever is caught, just not by an assertion).
``survived``
    every test passed with the bug in place: a test is missing or too weak.
``error``
    pytest could not run the tests (collection or usage error, exit status 2-5):
    the mutant's test list is wrong, which says nothing about the tests' power.
``stale``
    the mutant's text is no longer in its file exactly as often as it says (the
    source moved on): the mutant must be rewritten.

Before the mutants, the union of their tests runs once on an unmutated copy
(the baseline); if it fails, nothing else runs, since a kill would mean nothing.

Usage (``make mutants`` runs all of them)::

    .venv/bin/python mutation/run.py                # all mutants, 2 at a time
    .venv/bin/python mutation/run.py --list         # names and what each guards
    .venv/bin/python mutation/run.py --only tc-rule-deleted --only floor-keeps-vx
    .venv/bin/python mutation/run.py --markdown table.md --json results.json

Exit status 0 if every mutant selected was killed, 1 otherwise, 2 on bad input.

A mutant table entry::

    [[mutant]]
    name = "floor-keeps-vx"                 # unique, used by --only
    guards = "the thermal floor draws a new v_x"   # the law the tests defend
    file = "src/granular_clock/md/engine.py"
    find = "fd[i, VX], fd[i, VY] = thermal_floor_velocity("
    replace = "_, fd[i, VY] = thermal_floor_velocity("
    occurrences = 1                         # optional: how often `find` occurs (all replaced)
    tests = ["tests/md/test_floor_in_engine.py"]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MUTANT_DIR = ROOT / "mutation" / "mutants"
COPIED = ("src", "tests", "pyproject.toml")
IGNORED = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")


@dataclass(frozen=True)
class Mutant:
    """One deliberate bug and the tests meant to catch it."""

    name: str
    guards: str
    file: str
    find: str
    replace: str
    tests: tuple[str, ...]
    occurrences: int = 1
    source: str = ""  # the table it came from


@dataclass
class Outcome:
    mutant: Mutant
    status: str
    seconds: float
    first_failure: str = ""
    detail: str = ""
    log: list[str] = field(default_factory=list)


class MutantTableError(ValueError):
    """A mutant table that cannot be used (reported with exit status 2)."""


def load_mutants(folder: Path = MUTANT_DIR) -> list[Mutant]:
    """All mutants of the ``*.toml`` tables in ``folder``, in file then table order."""
    mutants: list[Mutant] = []
    keys = {"name", "guards", "file", "find", "replace", "tests", "occurrences"}
    for path in sorted(folder.glob("*.toml")):
        with path.open("rb") as fh:
            data = tomllib.load(fh)
        for k, entry in enumerate(data.get("mutant", [])):
            where = f"{path.name} mutant #{k + 1}"
            unknown = set(entry) - keys
            missing = {"name", "guards", "file", "find", "replace", "tests"} - set(entry)
            if unknown or missing:
                raise MutantTableError(
                    f"{where}: unknown keys {sorted(unknown)}, missing keys {sorted(missing)}"
                )
            if not entry["tests"]:
                raise MutantTableError(f"{where} ({entry['name']}): no tests named")
            mutants.append(Mutant(
                name=entry["name"], guards=entry["guards"], file=entry["file"],
                find=entry["find"], replace=entry["replace"], tests=tuple(entry["tests"]),
                occurrences=int(entry.get("occurrences", 1)), source=path.name,
            ))
    names = [m.name for m in mutants]
    doubles = sorted({n for n in names if names.count(n) > 1})
    if doubles:
        raise MutantTableError(f"mutant names used twice: {doubles}")
    return mutants


def make_copy(parent: Path) -> Path:
    """A fresh copy of the sources and tests under ``parent``."""
    copy = Path(tempfile.mkdtemp(prefix="copy-", dir=parent))
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, copy / name, ignore=IGNORED)
        else:
            shutil.copy2(src, copy / name)
    return copy


def apply(mutant: Mutant, copy: Path) -> str | None:
    """Apply ``mutant`` inside ``copy``; returns why it is stale, or None."""
    path = copy / mutant.file
    if not path.is_file():
        return f"{mutant.file} does not exist"
    text = path.read_text()
    found = text.count(mutant.find)
    if found != mutant.occurrences:
        return f"text found {found} times in {mutant.file}, expected {mutant.occurrences}"
    path.write_text(text.replace(mutant.find, mutant.replace))
    return None


def run_tests(copy: Path, tests: tuple[str, ...], timeout: float, python: str):
    """Run pytest on ``tests`` inside ``copy``; returns (return code or None on
    timeout, output)."""
    env = dict(os.environ)
    env.update({
        "PYTHONPATH": str(copy / "src"),
        "NUMBA_CACHE_DIR": str(copy / ".numba-cache"),
        "MPLBACKEND": "Agg",
        "PYTHONDONTWRITEBYTECODE": "1",
    })
    env.pop("NUMBA_DISABLE_JIT", None)
    # the first line proves which package the tests import: the copy, not the checkout
    cmd = [python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header",
           "-o", "addopts=", *tests]
    probe = [python, "-c", "import granular_clock; print(granular_clock.__file__)"]
    where = subprocess.run(probe, cwd=copy, env=env, capture_output=True, text=True, timeout=60)
    if not where.stdout.strip().startswith(str(copy)):
        raise RuntimeError(f"the tests would import {where.stdout.strip() or where.stderr}, "
                           f"not the copy in {copy}")
    try:
        proc = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        return None, out
    return proc.returncode, proc.stdout + proc.stderr


def first_failure(output: str) -> str:
    """The first failing test of a pytest report, without its parameters."""
    match = re.search(r"^(?:FAILED|ERROR) (\S+)", output, flags=re.MULTILINE)
    return match.group(1).split("[")[0] if match else ""


def run_mutant(mutant: Mutant, parent: Path, timeout: float, python: str) -> Outcome:
    start = time.monotonic()
    copy = make_copy(parent)
    try:
        stale = apply(mutant, copy)
        if stale:
            return Outcome(mutant, "stale", time.monotonic() - start, detail=stale)
        code, output = run_tests(copy, mutant.tests, timeout, python)
    finally:
        shutil.rmtree(copy, ignore_errors=True)
    seconds = time.monotonic() - start
    if code is None:
        return Outcome(mutant, "killed (timeout)", seconds, detail=f"> {timeout:.0f} s")
    if code == 0:
        return Outcome(mutant, "survived", seconds)
    if code == 1:
        return Outcome(mutant, "killed", seconds, first_failure=first_failure(output))
    tail = " | ".join(output.strip().splitlines()[-3:])
    return Outcome(mutant, "error", seconds, detail=f"pytest exit {code}: {tail}")


def baseline(mutants: list[Mutant], parent: Path, timeout: float, python: str) -> None:
    tests: list[str] = []
    for m in mutants:
        tests.extend(t for t in m.tests if t not in tests)
    copy = make_copy(parent)
    try:
        start = time.monotonic()
        code, output = run_tests(copy, tuple(tests), timeout * 3, python)
    finally:
        shutil.rmtree(copy, ignore_errors=True)
    if code != 0:
        sys.stdout.write(output[-4000:])
        raise SystemExit(f"baseline failed (pytest exit {code}): the unmutated tests must "
                         "pass before a kill means anything")
    print(f"baseline: {len(tests)} test selections pass on the unmutated copy "
          f"({time.monotonic() - start:.0f} s)", flush=True)


def markdown(outcomes: list[Outcome]) -> str:
    rows = ["| mutant | guards | tests run | result | caught by | time (s) |",
            "|---|---|---|---|---|---|"]
    for o in outcomes:
        tests = "<br>".join(f"`{t}`" for t in o.mutant.tests)
        caught = f"`{o.first_failure}`" if o.first_failure else o.detail
        rows.append(f"| `{o.mutant.name}` | {o.mutant.guards} | {tests} | {o.status} | "
                    f"{caught} | {o.seconds:.0f} |")
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", default=[], metavar="NAME",
                        help="run only this mutant (repeatable)")
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    parser.add_argument("--jobs", type=int, default=2, help="mutants run at once (default 2)")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="seconds before a mutant's tests count as hung (default 900)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the unmutated run of the tests")
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    parser.add_argument("--json", type=Path, help="also write the outcomes as JSON")
    parser.add_argument("--python", default=str(ROOT / ".venv" / "bin" / "python"),
                        help="interpreter with the package's dependencies (default .venv)")
    args = parser.parse_args(argv)
    try:
        mutants = load_mutants()
    except (MutantTableError, tomllib.TOMLDecodeError) as exc:
        print(f"mutation: {exc}", file=sys.stderr)
        return 2
    if args.only:
        unknown = sorted(set(args.only) - {m.name for m in mutants})
        if unknown:
            print(f"mutation: no mutant named {unknown}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m.name in args.only]
    if args.list:
        for m in mutants:
            print(f"{m.name:34s} {m.guards}  [{m.source}]")
        return 0
    if args.jobs < 1 or args.timeout <= 0:
        print("mutation: --jobs must be >= 1 and --timeout > 0", file=sys.stderr)
        return 2
    if not Path(args.python).exists():
        print(f"mutation: no interpreter at {args.python}: run `make test` once first",
              file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="granular-clock-mutants-") as tmp:
        parent = Path(tmp)
        if not args.no_baseline:
            baseline(mutants, parent, args.timeout, args.python)
        outcomes: list[Outcome] = []
        total_start = time.monotonic()
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(run_mutant, m, parent, args.timeout, args.python)
                       for m in mutants]
            for k, fut in enumerate(futures):
                o = fut.result()
                outcomes.append(o)
                print(f"[{k + 1}/{len(mutants)}] {o.mutant.name}: {o.status} "
                      f"{o.first_failure or o.detail} ({o.seconds:.0f} s)", flush=True)
    table = markdown(outcomes)
    print()
    print(table)
    killed = sum(o.status.startswith("killed") for o in outcomes)
    print(f"{killed} of {len(outcomes)} mutants killed in "
          f"{time.monotonic() - total_start:.0f} s")
    if args.markdown:
        args.markdown.write_text(table)
    if args.json:
        args.json.write_text(json.dumps([
            {"name": o.mutant.name, "guards": o.mutant.guards, "file": o.mutant.file,
             "tests": list(o.mutant.tests), "status": o.status, "seconds": round(o.seconds, 1),
             "first_failure": o.first_failure, "detail": o.detail} for o in outcomes
        ], indent=2))
    return 0 if killed == len(outcomes) else 1


if __name__ == "__main__":
    raise SystemExit(main())
