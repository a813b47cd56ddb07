"""Run ``docs/tutorial.py`` (jupytext percent format) cell by cell and write
``docs/tutorial.md``: its markdown cells as text, its code cells as fenced python
blocks, what each code cell prints as a text block after it, and each figure it
saves (``docs/figures/tutorial_*.png``) embedded after it.

Run from the repository's root (``make tutorial``)::

    python docs/render_tutorial.py                # the full-length run (default)
    python docs/render_tutorial.py --check        # only: is tutorial.md in step?

The length is the tutorial's own ``GRANULAR_CLOCK_TUTORIAL_DURATION`` (default
its full length); the page says the length it was rendered at.  ``--check``
exits with status 1 if a cell of the script is missing from the page
(``tests/test_tutorial.py`` checks the same).

The percent format is parsed here (a few lines, no jupytext needed): a line
``# %%`` starts a code cell, ``# %% [markdown]`` a markdown cell whose lines drop
their leading ``# ``; the jupytext header (the comment block between ``# ---``
lines at the top) is skipped.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
SCRIPT = DOCS / "tutorial.py"
PAGE = DOCS / "tutorial.md"
FIGURES = DOCS / "figures"
FIGURE_GLOB = "tutorial_*.png"


def parse_cells(text: str) -> list[tuple[str, str]]:
    """The cells of a percent-format script: ``(kind, source)`` with ``kind``
    ``"markdown"`` or ``"code"``; markdown without its ``# `` prefixes, code as
    written (leading and trailing blank lines dropped)."""
    lines = text.splitlines()
    if lines and lines[0].strip() == "# ---":  # the jupytext header
        end = next((i for i in range(1, len(lines)) if lines[i].strip() == "# ---"), None)
        if end is not None:
            lines = lines[end + 1:]
    cells: list[tuple[str, list[str]]] = []
    for line in lines:
        if line.startswith("# %%"):
            kind = "markdown" if "[markdown]" in line else "code"
            cells.append((kind, []))
        elif cells:
            cells[-1][1].append(line)
    out = []
    for kind, body in cells:
        if kind == "markdown":
            body = [b[2:] if b.startswith("# ") else b.lstrip("#") for b in body]
        source = "\n".join(body).strip("\n")
        if source.strip():
            out.append((kind, source))
    return out


def missing_cells(script: str, page: str) -> list[str]:
    """The cells of ``script`` that ``page`` does not hold verbatim: each code cell
    as a fenced python block, each markdown cell as its text."""
    return [source for kind, source in parse_cells(script)
            if (f"```python\n{source}\n```" if kind == "code" else source) not in page]


def _figures(folder: Path) -> dict[Path, float]:
    return {p: p.stat().st_mtime_ns for p in folder.glob(FIGURE_GLOB)}


def render(script: Path = SCRIPT, page: Path = PAGE, figures: Path = FIGURES) -> str:
    """Execute ``script`` cell by cell (in the current folder) and write ``page``;
    returns the page's text."""
    os.environ["GRANULAR_CLOCK_TUTORIAL_FIGURES"] = str(figures)
    namespace: dict[str, object] = {"__name__": "__main__", "__file__": str(script)}
    parts: list[str] = []
    for kind, source in parse_cells(script.read_text()):
        if kind == "markdown":
            parts.append(source)
            continue
        parts.append(f"```python\n{source}\n```")
        before = _figures(figures) if figures.exists() else {}
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            exec(compile(source, str(script), "exec"), namespace)  # noqa: S102
        text = printed.getvalue().rstrip()
        sys.stdout.write(printed.getvalue())
        if text:
            parts.append(f"```text\n{text}\n```")
        after = _figures(figures)
        for path in sorted(p for p, t in after.items() if before.get(p) != t):
            rel = os.path.relpath(path, page.parent)
            parts.append(f"![{path.stem}]({Path(rel).as_posix()})")
    head = (f"<!-- Written by docs/render_tutorial.py from docs/tutorial.py (duration "
            f"{namespace.get('duration', '?')}); edit the script, not this page. -->")
    content = "\n\n".join([head, *parts]) + "\n"
    page.write_text(content)
    return content


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="only check that every cell is on the page")
    args = parser.parse_args(argv)
    if args.check:
        missing = missing_cells(SCRIPT.read_text(),
                                PAGE.read_text() if PAGE.exists() else "")
        if missing:
            first = missing[0].splitlines()[0]
            print(f"docs/tutorial.md is out of step with docs/tutorial.py: {len(missing)} "
                  f"cell(s) missing (first: {first!r}); run make tutorial",
                  file=sys.stderr)
            return 1
        return 0
    render()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
