"""typed_usage.py, typical user code, passes ``mypy --strict`` against the
package the tests import (its stubs and annotations), and runs."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import satcons

USAGE = Path(__file__).with_name("typed_usage.py")
# The folder holding the package under test, so mypy reads the same one.
PACKAGE_ROOT = Path(satcons.__file__).resolve().parents[1]


def _mypy(tmp_path: Path, source: Path) -> subprocess.CompletedProcess:
    # --strict for the user's code; the package's own internals are not
    # what this checks (only the types it shows its users).
    (tmp_path / "mypy.ini").write_text("[mypy]\nstrict = True\n\n[mypy-satcons.*]\nignore_errors = True\n")
    return subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(tmp_path / "mypy.ini"),
                           "--no-incremental", "--cache-dir", str(tmp_path / "cache"), str(source)],
                          capture_output=True, text=True, cwd=tmp_path, env=_mypy_env())


def _mypy_env() -> dict:
    """An installed package mypy finds by itself (and refuses site-packages
    on MYPYPATH); a source tree on the path it is pointed at."""
    if PACKAGE_ROOT.name in ("site-packages", "dist-packages"):
        return {"PATH": ""}
    return {"MYPYPATH": str(PACKAGE_ROOT), "PATH": ""}


def test_mypy_strict_accepts_typical_user_code(tmp_path):
    pytest.importorskip("mypy")
    out = _mypy(tmp_path, USAGE)
    assert out.returncode == 0, out.stdout + out.stderr


def test_mypy_strict_rejects_a_misuse(tmp_path):
    """The check has teeth: a result array is not a string, a state is not a graph."""
    pytest.importorskip("mypy")
    bad = tmp_path / "bad.py"
    bad.write_text("import satcons as sc\n"
                   "m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))\n"
                   "res = sc.simulate(m, [1.0, 0.0, 0.0, 0.0])\n"
                   "s: str = res.y\n"
                   "sc.SingleIntegrator([1.0, 2.0], sc.Saturation(1.0))\n")
    out = _mypy(tmp_path, bad)
    assert out.returncode == 1, out.stdout + out.stderr
    assert 'Incompatible types in assignment (expression has type "ndarray' in out.stdout
    assert 'Argument 1 to "SingleIntegrator" has incompatible type' in out.stdout


def test_mypy_strict_sees_the_real_types_of_plots_and_loaded_results(tmp_path):
    """Plots are matplotlib Axes whose .figure is a Figure, and a loaded
    result is one of the three result classes: none of them is Any."""
    pytest.importorskip("mypy")
    pytest.importorskip("matplotlib")
    bad = tmp_path / "bad.py"
    bad.write_text("import satcons as sc\n"
                   "import satcons.plot as sp\n"
                   "g = sc.Graph.ring(4)\n"
                   "a: str = sp.graph(g)\n"
                   "f: str = sp.graph(g).figure\n"
                   "m = sc.SingleIntegrator(g, sc.Saturation(1.0))\n"
                   "res = sc.simulate(m, [1.0, 0.0, 0.0, 0.0])\n"
                   "sp.trajectories(res).figure.savefig('ring.png')\n"
                   "sp.trajectories(res).figure.no_such_method()\n"
                   "back = sc.load_result('run.npz')\n"
                   "y = back.y\n"
                   "d: int = res.to_xarray()\n")
    out = _mypy(tmp_path, bad)
    assert out.returncode == 1, out.stdout + out.stderr
    for want in ('bad.py:4: error: Incompatible types in assignment (expression has type "Axes"',
                 'bad.py:5: error: Incompatible types in assignment (expression has type "Figure"',
                 'bad.py:9: error: "Figure" has no attribute "no_such_method"',
                 'bad.py:11: error: Item "SweepResult" of "SimulationResult | SweepResult | DomainResult" has no '
                 'attribute "y"',
                 'bad.py:12: error: Incompatible types in assignment (expression has type "Dataset"'):
        assert want in out.stdout, out.stdout
    assert "bad.py:8:" not in out.stdout, out.stdout


def _pyright() -> str:
    """basedpyright (pyright's engine, shipped on PyPI with its own Node.js) or pyright."""
    here = Path(sys.executable).parent
    for name in ("basedpyright", "pyright"):
        exe = shutil.which(name, path=str(here)) or shutil.which(name)
        if exe:
            return exe
    pytest.skip("neither basedpyright nor pyright is installed")


def test_pyright_accepts_typical_user_code(tmp_path):
    exe = _pyright()
    (tmp_path / "pyrightconfig.json").write_text(json.dumps(
        {"extraPaths": [str(PACKAGE_ROOT)], "typeCheckingMode": "standard"}))
    (tmp_path / "typed_usage.py").write_text(USAGE.read_text())
    out = subprocess.run([exe, "--pythonpath", sys.executable, "typed_usage.py"], capture_output=True,
                         text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "0 errors" in out.stdout, out.stdout


def test_the_typed_usage_runs(tmp_path):
    pytest.importorskip("matplotlib")
    out = subprocess.run([sys.executable, str(USAGE)], capture_output=True, text=True, cwd=tmp_path,
                         env={"MPLBACKEND": "Agg", "PATH": "", "PYTHONPATH": ":".join(sys.path)})
    assert out.returncode == 0, out.stdout + out.stderr
