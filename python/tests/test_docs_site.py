"""The documentation site's sources: the guide has examples (test_docs_blocks
runs them and checks their output), and the API reference covers every
public name. (scripts/test builds the site itself, with warnings as errors.)"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import satcons

DOCS = Path(__file__).resolve().parents[2] / "docs"
PAGES = [DOCS / "index.md", *sorted((DOCS / "guide").glob("*.md"))]


def _blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S)


def test_the_guide_has_examples():
    assert sum(len(_blocks(p)) for p in PAGES) >= 10


def test_the_api_reference_covers_every_public_name():
    documented = set(re.findall(r"^::: satcons\.(\w+)", "\n".join(
        p.read_text(encoding="utf-8") for p in (DOCS / "api").glob("*.md")), re.M))
    missing = sorted(set(satcons.__all__) - documented - {"plot"})
    assert not missing, f"not in docs/api/*.md: {missing}"


def test_every_page_is_in_the_navigation():
    nav = (DOCS.parent / "mkdocs.yml").read_text(encoding="utf-8")
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if "_hooks" not in p.parts}
    missing = sorted(p for p in pages if f": {p}" not in nav)
    assert not missing, f"pages not in mkdocs.yml's nav: {missing}"


def test_the_site_names_its_address():
    """site_url is set (the sitemap's addresses and the 404 page's links come
    from it): Read the Docs' address with its sub-path where it builds the
    site, the host's root elsewhere."""
    text = (DOCS.parent / "mkdocs.yml").read_text(encoding="utf-8")
    found = re.search(r"^site_url: *(.+)$", text, re.M)
    assert found, "mkdocs.yml sets no site_url"
    value = found.group(1)
    assert "READTHEDOCS_CANONICAL_URL" in value
    assert re.search(r"""["']https://satcons\.readthedocs\.io/["']""", value), value


def test_the_site_url_follows_the_build(monkeypatch):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    from mkdocs.config import load_config

    config = str(DOCS.parent / "mkdocs.yml")
    monkeypatch.delenv("READTHEDOCS_CANONICAL_URL", raising=False)
    assert load_config(config).site_url == "https://satcons.readthedocs.io/"
    monkeypatch.setenv("READTHEDOCS_CANONICAL_URL", "https://satcons.readthedocs.io/en/latest/")
    assert load_config(config).site_url == "https://satcons.readthedocs.io/en/latest/"
