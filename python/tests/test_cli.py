import csv
import json
import subprocess
import sys

import pytest

from satcons import paper

SCEN = paper.scenario_dir()


def run(*args):
    return subprocess.run([sys.executable, "-m", "satcons.cli", *args], capture_output=True, text=True)


def test_paper_reproduces_section_6(tmp_path):
    r = run("paper", "--out", str(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "12/12 observations agree" in r.stdout
    for name in [k for k, _, _ in paper.CASES] + ["fig4_graphs", "fig9_graph"]:
        data = (tmp_path / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000, name
    rows = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert len(rows) == 12 and all(r["agrees"] == "yes" for r in rows)
    assert {r["theorem"] for r in rows} == {"3.1", "4.1", "4.2", "5.1", "5.2"}
    assert "lambda_2 = 0.5331" in (tmp_path / "summary.md").read_text()


@pytest.mark.parametrize("fmt", ["csv", "npz", "json"])
def test_run(tmp_path, fmt):
    r = run("run", str(SCEN / "fig6b.toml"), "--out", str(tmp_path), "--format", fmt, "--plot")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / f"fig6b.{fmt}").exists() and (tmp_path / "fig6b.png").exists()
    assert "theorem:        4.2" in r.stdout
    if fmt == "json":
        d = json.loads((tmp_path / "fig6b.json").read_text())
        assert d["columns"] == ["x0", "x1", "x2", "x3"] and len(d["y"]) == 4


def test_predict():
    r = run("predict", str(SCEN / "fig6b.toml"), "--json")
    d = json.loads(r.stdout)
    assert d["theorem"] == "4.2" and d["consensus"] is False and d["limit"] == [2.0, 1.0, 1.0, 1.0]


BROKEN = """model = "single"
t_span = [0.0, 10.0]
colour = "blue"
[graph]
kind = "generator"
generator = "ring"
n = "six"
[saturation]
kind = "symmetric"
levels = -1.0
[initial]
kind = "uniform"
lo = 1.0
"""


def test_validate_good_and_broken(tmp_path):
    r = run("validate", *[str(p) for p in sorted(SCEN.glob("*.toml"))])
    assert r.returncode == 0 and r.stdout.count(": ok") == 12
    bad = tmp_path / "bad.toml"
    bad.write_text(BROKEN)
    r = run("validate", str(bad))
    assert r.returncode == 1
    for where in ["line 3, key 'colour'", "line 7, key 'graph.n'", "key 'initial'", "s[0] = -1"]:
        assert where in r.stdout, r.stdout
    r = run("run", str(bad))
    assert r.returncode == 1 and "error:" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "syntax.toml").write_text("model = \n")
    r = run("validate", str(tmp_path / "syntax.toml"))
    assert r.returncode == 1 and "line 1" in r.stdout


def test_sweep_cli(tmp_path):
    r = run("sweep", str(SCEN / "fig10a.toml"), "--samples", "200", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "disagree 0" in r.stdout
    assert (tmp_path / "fig10a_sweep.png").exists()


def test_help_has_examples():
    for cmd in ["paper", "run", "predict", "validate", "sweep"]:
        r = run(cmd, "--help")
        assert r.returncode == 0 and "example" in r.stdout and "satcons " + cmd in r.stdout
