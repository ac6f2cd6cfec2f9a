"""The README's Python examples type-check against the package's stubs (test_docs_blocks runs them)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_the_readme_has_python_examples():
    assert _blocks()


def test_mypy_accepts_the_readme_examples(tmp_path):
    pytest.importorskip("mypy")
    for k, code in enumerate(_blocks()):
        path = tmp_path / f"readme_{k}.py"
        path.write_text(code)
        out = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--strict-optional",
                              "--ignore-missing-imports", "--cache-dir", str(tmp_path / "cache"), str(path)],
                             capture_output=True, text=True, cwd=tmp_path)
        assert out.returncode == 0, f"README block {k}:\n{out.stdout}{out.stderr}"
