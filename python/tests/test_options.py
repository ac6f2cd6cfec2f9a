"""One options model: the names, defaults and checks are the core's, and
every entry point (simulate, sweep, domain_of_attraction, scenario files)
takes every option."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import satcons as sc
from satcons._options import SolverOptions

ROOT = Path(__file__).resolve().parents[2]


def _model():
    return sc.SingleIntegrator(sc.Graph.ring(8), sc.Saturation(1.0))


X0 = np.array([3.0, -2.0, 0.5, 1.0, -1.5, 0.2, 2.5, -0.7])


def test_the_typed_dict_names_exactly_the_cores_options():
    assert set(SolverOptions.__annotations__) == set(sc.default_options())


def test_defaults_come_from_the_core():
    d = sc.default_options()
    assert d["rtol"] == 1e-6 and d["atol"] == 1e-9 and d["max_steps"] == 10**6
    assert d["max_step"] is None and d["locate_kinks"] is True and d["error_norm"] == "max"
    res = sc.simulate(_model(), X0, (0.0, 5.0))
    assert res.options == d


def test_no_python_signature_redeclares_a_default():
    """Python passes options through by name; a literal default for one of
    them in a signature would be a second place to change it."""
    names = "|".join(sc.default_options())
    pattern = re.compile(rf"^\s*({names})\s*:[^=\n]*=\s*(?!None)", re.M)
    for path in (ROOT / "python" / "satcons").glob("*.py"):
        if path.name == "_options.py":
            continue
        hits = pattern.findall(path.read_text())
        assert not hits, f"{path.name} declares defaults for {hits}"


def test_every_documented_option_is_in_the_options_page():
    page = (ROOT / "docs" / "options.md").read_text()
    for name in sc.default_options():
        assert f"`{name}`" in page, name


@pytest.mark.parametrize("options", [
    dict(max_step=0.05),
    dict(rtol=1e-9, atol=1e-12),
    dict(first_step=1e-3, locate_kinks=True),
    dict(steady_tol=1e-4),
    dict(rtol_vec=[1e-8] * 8, atol_vec=np.full(8, 1e-11)),
    dict(max_steps=40),
])
def test_a_sweep_row_is_the_simulate_run_with_the_same_options(options):
    m = _model()
    one = sc.simulate(m, X0, (0.0, 20.0), **options)
    many = sc.sweep(m, np.vstack([X0, -X0]), (0.0, 20.0), progress=False, **options)
    np.testing.assert_array_equal(many.x_final[0], one.x_final)
    assert many.status[0] == one.status
    assert many.nfev[0] == one.nfev


def test_options_change_the_run():
    m = _model()
    base = sc.simulate(m, X0, (0.0, 20.0))
    capped = sc.simulate(m, X0, (0.0, 20.0), max_step=0.01)
    assert capped.naccept >= 2000 > base.naccept
    assert sc.simulate(m, X0, (0.0, 20.0), max_steps=5).status == "max_steps"
    d = sc.domain_of_attraction(m, 6, box=(-2, 2), t_span=(0.0, 20.0), progress=False, max_steps=5)
    assert set(d.sweep.status) == {"max_steps"}


def test_none_means_the_default():
    m = _model()
    a = sc.simulate(m, X0, (0.0, 5.0), max_step=None, rtol=None)
    b = sc.simulate(m, X0, (0.0, 5.0))
    np.testing.assert_array_equal(a.y, b.y)


@pytest.mark.parametrize("options, words", [
    (dict(shiny=True), ["shiny"]),
    (dict(max_steps=1.5), ["max_steps", "whole number"]),
    (dict(max_steps=True), ["max_steps"]),
    (dict(rtol=True), ["rtol", "real number"]),
    (dict(rtol="tight"), ["rtol", "real number"]),
    (dict(locate_kinks=1), ["locate_kinks", "boolean"]),
    (dict(locate_kinks="no"), ["locate_kinks"]),
    (dict(max_step=1j), ["max_step"]),
    (dict(rtol=-1.0), ["rtol", ">= 0"]),
    (dict(rtol=float("nan")), ["rtol"]),
    (dict(max_step=0.0), ["max_step", "positive"]),
    (dict(rtol_vec=[1e-6] * 3), ["rtol_vec", "8"]),
    (dict(rtol_vec=np.zeros((2, 4))), ["rtol_vec"]),
    (dict(rtol_vec=[1e-6] * 5 + [-1.0] + [1e-6] * 2), ["rtol_vec", "entry 5", ">= 0"]),
    (dict(atol_vec=[1e-9] * 7 + [np.inf]), ["atol_vec", "entry 7"]),
    (dict(rtol_vec=[1e-6] * 8, rtol=-1.0), ["rtol = -1", ">= 0"]),
    (dict(atol_vec=[1e-9] * 8, atol=float("nan")), ["atol = NaN", "finite"]),
    (dict(rtol_vec=[0.0] * 8, atol_vec=[1e-9] * 4 + [0.0] + [1e-9] * 3), ["atol_vec", "entry 4", "both be zero"]),
    (dict(memory_budget=-1), ["memory_budget"]),
    (dict(max_steps=2**70), ["max_steps"]),
    (dict(stiffness_every=0), ["stiffness_every"]),
])
def test_bad_options_are_refused_by_name_everywhere(options, words):
    m = _model()
    calls = [lambda: sc.simulate(m, X0, (0.0, 1.0), **options),
             lambda: sc.sweep(m, X0[None, :], (0.0, 1.0), progress=False, **options),
             lambda: sc.domain_of_attraction(m, 2, t_span=(0.0, 1.0), progress=False, **options)]
    for call in calls:
        with pytest.raises(sc.OptionError) as e:
            call()
        for w in words:
            assert w in str(e.value), (w, str(e.value))


def test_every_bad_option_is_reported_at_once():
    with pytest.raises(sc.OptionError) as e:
        sc.simulate(_model(), X0, (0.0, 1.0), shiny=1, max_steps=2.5, locate_kinks="yes")
    msg = str(e.value)
    assert "shiny" in msg and "max_steps" in msg and "locate_kinks" in msg


SCENARIO = """
model = "single"
t_span = [0.0, 20.0]
[graph]
kind = "generator"
generator = "ring"
n = 8
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "explicit"
values = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2, 2.5, -0.7]
[output]
n_points = 0
[solver]
"""


def test_a_scenario_takes_every_option_and_runs_as_simulate_does(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO + "rtol = 1e-8\nmax_step = 0.05\nfirst_step = 1e-3\ncheck_invariants = false\n"
                 "stiffness_every = 500\nrtol_vec = [1e-8, 1e-8, 1e-8, 1e-8, 1e-8, 1e-8, 1e-8, 1e-8]\n")
    s = sc.load_scenario(p)
    assert s.options["max_step"] == 0.05 and s.options["check_invariants"] is False
    assert s.options["stiffness_every"] == 500 and s.options["rtol_vec"] == [1e-8] * 8
    a = s.simulate()
    b = sc.simulate(s.model, s.x0, (0.0, 20.0), rtol=1e-8, max_step=0.05, first_step=1e-3,
                    check_invariants=False, stiffness_every=500, rtol_vec=[1e-8] * 8)
    np.testing.assert_array_equal(a.y, b.y)


def test_a_scenario_reports_every_bad_option_at_its_line(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO + "max_steps = 1.5\nshiny = true\nlocate_kinks = 1\nmax_step = -2.0\n")
    problems = sc.validate_scenario(p)
    first = SCENARIO.count("\n") + 1
    text = "\n".join(problems)
    assert f"line {first}, key 'solver.max_steps'" in text, text
    assert f"line {first + 1}, key 'solver.shiny'" in text, text
    assert f"line {first + 2}, key 'solver.locate_kinks'" in text, text
    # Range checks run once the types are right.
    p.write_text(SCENARIO + "max_step = -2.0\n")
    assert any(f"line {first}, key 'solver.max_step'" in q for q in sc.validate_scenario(p))


def test_the_options_page_gives_the_cores_defaults():
    rows = {}
    for line in (ROOT / "docs" / "options.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith("`") and cells[2].startswith("`"):
            rows[cells[0].strip("`")] = cells[2].strip("`")
    defaults = sc.default_options()
    assert set(rows) == set(defaults)
    for name, value in defaults.items():
        assert rows[name] == repr(value), name
