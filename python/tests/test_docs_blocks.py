"""Every Python block of the README and the documentation pages runs, and
prints what the page says it prints.

A page's Python blocks run in order in one interpreter (a page builds on its
earlier blocks). A ```` ```text ```` block right after a Python block is that
block's output, compared as doctest compares (``...`` matches anything,
whitespace runs are one space); a block that prints without one fails. The README's paper table is the run-stable
part of ``satcons paper``'s, and its Rust block is the one ``cargo test``
runs (``crates/satcons-core/tests/it/readme.rs``).
"""

from __future__ import annotations

import doctest
import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
PAGES = [README, *sorted(p for p in (ROOT / "docs").rglob("*.md") if "_hooks" not in p.parts)]
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)

RUNNER = r"""
import contextlib, io, json, sys, traceback
blocks = json.load(open(sys.argv[1]))
env = {"__name__": "__main__"}
outs = []
for k, code in enumerate(blocks):
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            exec(compile(code, f"<block {k}>", "exec"), env)
    except BaseException:
        outs.append(buf.getvalue())
        json.dump({"outs": outs, "failed": k, "error": traceback.format_exc()}, open(sys.argv[2], "w"))
        sys.exit(0)
    outs.append(buf.getvalue())
json.dump({"outs": outs, "failed": None}, open(sys.argv[2], "w"))
"""


def blocks(page: Path) -> list[tuple[str, str | None]]:
    """The page's Python blocks, each with the text block that follows it
    directly (its expected output) or None."""
    text = page.read_text(encoding="utf-8")
    found = list(FENCE.finditer(text))
    out = []
    for k, m in enumerate(found):
        if m.group(1) != "python":
            continue
        nxt = found[k + 1] if k + 1 < len(found) else None
        expect = None
        if nxt is not None and nxt.group(1) == "text" and not text[m.end():nxt.start()].strip():
            expect = nxt.group(2)
        out.append((m.group(2), expect))
    return out


def run_page(page: Path, tmp_path: Path) -> list[str]:
    code = [c for c, _ in blocks(page)]
    (tmp_path / "blocks.json").write_text(json.dumps(code))
    (tmp_path / "runner.py").write_text(RUNNER)
    proc = subprocess.run([sys.executable, str(tmp_path / "runner.py"), "blocks.json", "outs.json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600,
                          env={"MPLBACKEND": "Agg", "PATH": "", "PYTHONPATH": ":".join(sys.path)})
    assert proc.returncode == 0, proc.stderr
    res = json.loads((tmp_path / "outs.json").read_text())
    if res["failed"] is not None:
        k = res["failed"]
        pytest.fail(f"{page.relative_to(ROOT)}, Python block {k}:\n{code[k]}\n{res['error']}")
    return res["outs"]


CHECK = doctest.OutputChecker()
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def same(expected: str, got: str) -> bool:
    return CHECK.check_output(expected, got, FLAGS)


PAGES_WITH_CODE = [p for p in PAGES if blocks(p)]


@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_block_runs_and_prints_what_the_page_says(page, tmp_path):
    pytest.importorskip("matplotlib")
    pytest.importorskip("scipy")
    pytest.importorskip("networkx")
    outs = run_page(page, tmp_path)
    wrong = []
    for k, ((code, expect), got) in enumerate(zip(blocks(page), outs)):
        if expect is None and got.strip():
            # Output the page leaves off is the drift this file is here to catch.
            wrong.append(f"block {k} prints, and the page shows no output:\n{code}--- it prints:\n{got}")
        elif expect is not None and not same(expect, got):
            wrong.append(f"block {k}:\n{code}--- the page says:\n{expect}--- it prints:\n{got}")
    assert not wrong, f"{page.relative_to(ROOT)}:\n" + "\n".join(wrong)


def test_the_checker_can_fail():
    assert same("3.1 True 0.2\n", "3.1 True 0.2\n")
    assert same("a ... c\n", "a b b c\n")
    assert not same("3.1 True 0.0333...\n", "3.1 True 0.2\n")


# ----------------------------------------------------------- the README


def test_the_readme_is_a_front_page():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 120
    assert "`scripts/test`" in text and "\nscripts/test\n" in text
    assert len(blocks(README)) == 1
    assert all(expect is not None for _, expect in blocks(README))


def test_the_readme_links_lead_to_files():
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\((?!https?:|#)([^)]+)\)", text)
    assert targets
    missing = [t for t in targets if not (ROOT / t).exists()]
    assert not missing, missing


def test_the_readme_paper_table_is_what_satcons_paper_reports(tmp_path):
    from satcons import paper

    text = README.read_text(encoding="utf-8")
    m = re.search(r"<!-- paper-summary:start -->\n(.*?)<!-- paper-summary:end -->", text, re.S)
    assert m, "the README has no paper-summary markers"
    cases = paper.run(tmp_path, progress=lambda _m: None, figures=False)
    assert m.group(1).strip() == paper.markdown_table(cases, paper.STABLE).strip(), \
        "the README's table is stale: run scripts/update-readme"


def test_the_readme_rust_block_is_the_one_cargo_runs():
    text = README.read_text(encoding="utf-8")
    rust = [m.group(2) for m in FENCE.finditer(text) if m.group(1) == "rust"]
    assert len(rust) == 1
    test = (ROOT / "crates/satcons-core/tests/it/readme.rs").read_text(encoding="utf-8")
    m = re.search(r"// --8<-- \[start:readme\]\n(.*?)^\s*// --8<-- \[end:readme\]", test, re.S | re.M)
    assert m
    assert rust[0] == textwrap.dedent(m.group(1))
    assert len(rust[0].splitlines()) <= 6


def test_the_complete_scenario_example_is_a_valid_scenario(tmp_path):
    import satcons as sc

    page = ROOT / "docs" / "scenarios.md"
    toml = [m.group(2) for m in FENCE.finditer(page.read_text(encoding="utf-8")) if m.group(1) == "toml"]
    complete = [t for t in toml if t.startswith("name =")]
    assert len(complete) == 1
    path = tmp_path / "example.toml"
    path.write_text(complete[0])
    assert sc.validate_scenario(path) == []
    s = sc.load_scenario(path)
    assert s.model.n == 8 and s.model.topology.num_edges == 8
