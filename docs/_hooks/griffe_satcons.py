"""A griffe extension for the API reference.

The compiled module ``satcons._satcons`` is described to griffe by its stubs
(``_satcons.pyi``), which give the signatures but no docstrings: the
docstrings live in the compiled objects. This extension reads them from the
imported module and attaches them to the stub's objects. It also turns the
reStructuredText the docstrings use into Markdown: roles
(``:func:`simulate```) into code, ``Example::`` blocks into an Examples
section, other ``text::`` literal blocks into fenced code.
"""

from __future__ import annotations

import inspect
import re
from typing import Any

import griffe

# Imported now, before griffe puts the source tree on sys.path: the compiled
# module is in the installed package, not in python/.
import satcons._satcons as _compiled

_ROLE = re.compile(r":(?:py:)?(?:func|meth|class|attr|mod|data|exc|obj):`~?([^`]+)`")


def _literal_blocks(text: str) -> str:
    """rST literal blocks (a line ending ``::``, then an indented block) as
    Markdown: ``Example::`` starts a numpydoc Examples section, any other
    becomes a fenced block after a line ending in one colon."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line.rstrip().endswith("::"):
            out.append(line)
            i += 1
            continue
        indent = len(line) - len(line.lstrip())
        j = i + 1
        block: list[str] = []
        while j < len(lines) and (not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) > indent):
            block.append(lines[j])
            j += 1
        while block and not block[-1].strip():
            block.pop()
        if not any(b.strip() for b in block):
            out.append(line)
            i += 1
            continue
        body = inspect.cleandoc("\n".join(block)).split("\n")
        head = line.strip()[:-2]
        if head in ("Example", "Examples") and body[0].startswith(">>>"):
            out += ["Examples", "--------"] + body + [""]
        else:
            pad = " " * indent
            out += [line.rstrip()[:-1], "", pad + "```python"] + [pad + b for b in body] + [pad + "```", ""]
        i = j
    return "\n".join(out)


def _runtime(path: str) -> Any:
    """The live object at ``path`` (``satcons._satcons.Graph.ring``), or ``None``."""
    obj: Any = _compiled
    for name in path.split(".")[2:]:
        obj = getattr(obj, name, None)
        if obj is None:
            return None
    return obj


class SatconsDocstrings(griffe.Extension):
    """Docstrings of compiled objects from the runtime; rST roles as code."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        self._walk(pkg, set())

    def _walk(self, obj: griffe.Object, seen: set) -> None:
        if obj.path in seen:
            return
        seen.add(obj.path)
        if obj.docstring is None and obj.path.startswith("satcons._satcons"):
            live = _runtime(obj.path)
            doc = getattr(live, "__doc__", None) if live is not None else None
            if isinstance(doc, str) and doc.strip() and not (obj.is_class and doc is type.__doc__):
                obj.docstring = griffe.Docstring(inspect.cleandoc(doc), parent=obj)
        if obj.docstring is not None:
            obj.docstring.value = _literal_blocks(_ROLE.sub(r"`\1`", obj.docstring.value))
        for member in obj.members.values():
            if not member.is_alias:
                self._walk(member, seen)
