"""The reference docs (mkdocstrings, ``docs/reference``) render the package's
docstrings as Markdown: cross-references are ``[name][granular_clock.x.y]``, not
Sphinx roles, which would show raw (``:func:`...```).  ``make docs`` builds them
with ``--strict``, so every such reference and every link must resolve, and every
page of ``docs/`` must be in the navigation (``mkdocs.yml``)."""

from __future__ import annotations

import importlib
import re
import types
from pathlib import Path

import granular_clock

ROLE = re.compile(r":(func|mod|class|meth|data|attr|exc|obj):`")
ROOT = Path(granular_clock.__file__).parent
DOCS = Path(__file__).resolve().parents[1] / "docs"


def rendered_modules() -> set[str]:
    """The modules whose docstrings the reference shows: those of its ``:::`` lines,
    and those defining the functions and classes these re-export."""
    listed = {line.split()[1] for page in sorted((DOCS / "reference").glob("*.md"))
              for line in page.read_text().splitlines() if line.startswith("::: ")}
    out = set(listed)
    for name in listed:
        module = importlib.import_module(name)
        for attr in getattr(module, "__all__", ()):
            obj = getattr(module, attr, None)
            if isinstance(obj, type | types.FunctionType):
                out.add(obj.__module__)
    return {m for m in out if m.startswith("granular_clock")}


def test_no_sphinx_role_in_the_rendered_docstrings():
    modules = rendered_modules()
    assert {"granular_clock.md.run", "granular_clock.analysis.cycles"} <= modules
    found = []
    for name in sorted(modules):
        module = importlib.import_module(name)
        path = Path(module.__file__)
        found += [f"{path.relative_to(ROOT)}:{n}"
                  for n, line in enumerate(path.read_text().splitlines(), 1) if ROLE.search(line)]
    assert found == []


def test_every_page_is_in_the_navigation():
    nav = (DOCS.parent / "mkdocs.yml").read_text()
    pages = sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md"))
    assert [p for p in pages if f" {p}" not in nav] == []
    # and mkdocs --strict says so should one be left out
    assert re.search(r"omitted_files:\s*warn", nav)
