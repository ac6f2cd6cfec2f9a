"""Every public Python function and method names each of its parameters in
its docstring, so that ``help()`` explains every argument."""

from __future__ import annotations

import inspect

import satcons as sc
import satcons.paper as paper
import satcons.plot as plot


def _public():
    for name in sc.__all__:
        obj = getattr(sc, name)
        if inspect.isfunction(obj) or inspect.isbuiltin(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for m, f in vars(obj).items():
                if not m.startswith("_") and callable(f):
                    yield f"{name}.{m}", getattr(obj, m)
    for mod in (plot, paper):
        for name, f in vars(mod).items():
            if inspect.isfunction(f) and not name.startswith("_") and f.__module__ == mod.__name__:
                yield f"{mod.__name__}.{name}", f


def test_every_parameter_is_documented():
    missing = {}
    for name, f in _public():
        try:
            params = inspect.signature(f).parameters
        except (TypeError, ValueError):
            continue
        doc = inspect.getdoc(f) or ""
        gone = [p for p in params if p not in ("self", "cls") and not p.startswith("_") and p not in doc]
        if gone:
            missing[name] = gone
    assert not missing, missing


def test_the_main_functions_have_numpydoc_sections():
    for f in (sc.simulate, sc.sweep, sc.domain_of_attraction, plot.trajectories, plot.domain_of_attraction):
        doc = inspect.getdoc(f) or ""
        for section in ("Parameters\n----------", "Returns\n-------"):
            assert section in doc, (f.__name__, section)
