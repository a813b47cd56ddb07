"""Sampling profile of the compiled event loop, by function and by instruction.

``perf`` cannot name numba's JIT-compiled functions (they live in anonymous
memory), so this script names them itself: it compiles the kernels afresh, asks
numba where each function of the event loop's machine code sits
(``library.get_pointer_to_function``), copies those bytes out, then samples the
running loop with ``perf record -p`` and charges every sample to the function
(and instruction) it hit.  The instructions are disassembled by ``objdump`` from
the copied bytes, so what is shown is exactly the code that ran.

Needs ``perf`` (Debian's ``linux-perf``) and ``objdump`` (binutils) on PATH, and
a kernel that lets a process sample its child (``perf_event_paranoid <= 1``, or
root).  Not a test; prints a table.

Usage::

    python benchmarks/profile_engine.py                      # N = 600, 8 s of samples
    python benchmarks/profile_engine.py --discs 60000 --seconds 10 --annotate 0.5
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _child(n_discs: int, warm: int, folder: Path, ready: Path, box: str = "default",
           initial: str = "segregated") -> None:
    """Run in the profiled process: compile, dump the code map, then simulate until
    killed."""
    sys.path.insert(0, str(HERE))
    from engine import system  # the benchmark's systems

    from granular_clock.md import engine
    from granular_clock.md.simulation import Simulation

    sim = Simulation(system(n_discs, 10**6, box, initial))
    sim.advance(1e12, max_collisions=warm)
    lines = []
    for cres in engine.run_events.overloads.values():
        lib = cres.library
        obj = folder / "run_events.o"
        obj.write_bytes(lib._get_compiled_object())
        nm = subprocess.run(["nm", "--print-size", "--defined-only", str(obj)],
                            capture_output=True, text=True, check=True).stdout
        for row in nm.splitlines():
            parts = row.split()
            if len(parts) != 4 or parts[2] not in "TtWw":  # numba's are weak (linkonce)
                continue
            size = int(parts[1], 16)
            try:
                address = lib.get_pointer_to_function(parts[3])
            except Exception:  # noqa: BLE001 -- a symbol numba does not export
                continue
            if not address or size == 0:
                continue
            (folder / f"{address:x}.bin").write_bytes(ctypes.string_at(address, size))
            lines.append(f"{address:x} {size:x} {parts[3]}")
    (folder / "map.txt").write_text("\n".join(lines))
    ready.write_text(f"{sim.collisions} {time.process_time()}")
    while True:
        start_c = sim.collisions
        start_t = time.process_time()
        sim.advance(1e12, max_collisions=sim.collisions + 1_000_000)
        rate = (sim.collisions - start_c) / (time.process_time() - start_t)
        (folder / "rate.txt").write_text(f"{rate:.0f}")


def short_name(symbol: str) -> str:
    """``md.engine.run_events`` from numba's mangled ``_ZN14granular_clock2md6...``."""
    text = symbol.split(".", 1)[1] if symbol.startswith("cfunc.") else symbol
    if not text.startswith("_ZN"):
        return symbol[:60]
    pos = 3
    names = []
    while pos < len(text) and text[pos].isdigit():
        digits = re.match(r"\d+", text[pos:]).group()
        pos += len(digits)
        names.append(text[pos : pos + int(digits)])
        pos += int(digits)
    return ".".join(n for n in names if n != "granular_clock") or symbol[:60]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--discs", type=int, default=600, help="600, 6000 or 60000 (600)")
    parser.add_argument("--warm", type=float, default=2e6, help="collisions before sampling")
    parser.add_argument("--seconds", type=float, default=8.0, help="sampling time (8)")
    parser.add_argument("--box", choices=["default", "five-windows"], default="default",
                        help="the box, as engine.py's --box (default)")
    parser.add_argument("--initial", choices=["segregated", "random"], default="segregated",
                        help="initial state, as engine.py's --initial (segregated)")
    parser.add_argument("--listing", metavar="PATH",
                        help="write the whole annotated disassembly of the loop to PATH")
    parser.add_argument("--annotate", type=float, default=0.0, metavar="PERCENT",
                        help="also list every instruction with at least PERCENT of samples")
    args = parser.parse_args()
    for tool in ("perf", "objdump", "nm"):
        if shutil.which(tool) is None:
            sys.exit(f"profile_engine: {tool} is not on PATH")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ready = folder / "ready"
        env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "cache"))  # fresh compile
        code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import profile_engine as p; "
                f"p._child({args.discs}, {int(args.warm)}, __import__('pathlib').Path({tmp!r}), "
                f"__import__('pathlib').Path({str(ready)!r}), {args.box!r}, {args.initial!r})")
        child = subprocess.Popen([sys.executable, "-c", code], env=env)
        try:
            while not ready.exists():
                if child.poll() is not None:
                    sys.exit("profile_engine: the simulation failed to start")
                time.sleep(0.2)
            data = folder / "perf.data"
            subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", "4000", "-o",
                            str(data), "-p", str(child.pid), "--", "sleep", str(args.seconds)],
                           check=True, capture_output=True)
            rate = (folder / "rate.txt").read_text() if (folder / "rate.txt").exists() else "?"
        finally:
            child.kill()
            child.wait()
        ips = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip"],
                             capture_output=True, text=True, check=True).stdout.split()
        functions = []
        for row in (folder / "map.txt").read_text().splitlines():
            address, size, symbol = row.split(maxsplit=2)
            functions.append((int(address, 16), int(size, 16), symbol))
        functions.sort()
        per_function: collections.Counter[str] = collections.Counter()
        per_ip: collections.Counter[int] = collections.Counter()
        for text in ips:
            ip = int(text, 16)
            hit = "(outside the event loop's code)"
            for address, size, symbol in functions:
                if address <= ip < address + size:
                    hit = symbol
                    per_ip[ip] += 1
                    break
            per_function[hit] += 1
        total = max(len(ips), 1)
        print(f"N = {args.discs}: {len(ips)} samples over {args.seconds:g} s; "
              f"{rate} collisions per CPU second while sampled (perf running)")
        for symbol, count in per_function.most_common():
            print(f"  {100 * count / total:6.2f} %  {short_name(symbol)}")
        full = []
        if args.annotate > 0 or args.listing:
            for address, _size, symbol in functions:
                listing = subprocess.run(
                    ["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", "-M", "intel",
                     "--no-show-raw-insn", f"--adjust-vma={address:#x}",
                     str(folder / f"{address:x}.bin")], capture_output=True, text=True).stdout
                rows = []
                full.append(f"\n{short_name(symbol)}:")
                for line in listing.splitlines():
                    match = re.match(r"\s*([0-9a-f]+):\s*(.*)", line)
                    if match:
                        ip = int(match.group(1), 16)
                        share = 100 * per_ip.get(ip, 0) / total
                        full.append(f"{share:6.2f} %  +{ip - address:5x}  {match.group(2)}")
                        if args.annotate > 0 and share >= args.annotate:
                            rows.append(f"    {share:5.2f} %  +{ip - address:5x}  "
                                        f"{match.group(2)[:80]}")
                if rows:
                    print(f"\n  {short_name(symbol)}:")
                    print("\n".join(rows))
        if args.listing:
            Path(args.listing).write_text("\n".join(full) + "\n")


if __name__ == "__main__":
    main()
