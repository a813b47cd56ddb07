"""pyproject.toml's [project.urls] come from the repository's own records only:
CITATION.cff's ``repository-code`` (Repository) and ``url`` (Homepage), mkdocs.yml's
``site_url`` (Documentation).  None of them is set today, so no URL is published; the
day one is, this test asks for it in the metadata (and never for one made up)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _top_level(text: str, key: str) -> str | None:
    match = re.search(rf"^{re.escape(key)}:\s*[\"']?([^\"'\s#]+)", text, flags=re.M)
    return match.group(1) if match else None


def expected_urls() -> dict[str, str]:
    citation = (ROOT / "CITATION.cff").read_text()
    mkdocs = (ROOT / "mkdocs.yml").read_text()
    sources = {"Repository": _top_level(citation, "repository-code"),
               "Homepage": _top_level(citation, "url"),
               "Documentation": _top_level(mkdocs, "site_url")}
    return {name: url for name, url in sources.items() if url}


def test_project_urls_are_the_ones_the_repository_records():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project.get("urls", {}) == expected_urls()


def test_the_url_sources_are_read():
    assert _top_level("cff-version: 1.2.0\nrepository-code: \"https://x.org/r\"\n",
                      "repository-code") == "https://x.org/r"
    assert _top_level("site_name: a\nsite_url: https://d.org/\n", "site_url") == "https://d.org/"
    assert _top_level("site_name: a\n# site_url: https://d.org/\n", "site_url") is None
