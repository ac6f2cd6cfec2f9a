"""`satcons examples` and shipped scenarios found by name."""

from pathlib import Path

import pytest

from satcons import cli

SHIPPED = Path(cli.__file__).resolve().parent / "scenarios"


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list(capsys):
    code, out, _ = _run(capsys, "examples")
    assert code == 0
    lines = [line for line in out.splitlines() if line.startswith("fig")]
    names = sorted(p.stem for p in SHIPPED.glob("*.toml"))
    assert sorted(line.split()[0] for line in lines) == names and len(names) == 12
    assert any(line.startswith("fig5a ") and "Fig. 5(a)" in line and "time-varying" in line for line in lines)


def test_copy(capsys, tmp_path):
    dest = tmp_path / "mine"
    code, out, _ = _run(capsys, "examples", "--copy", str(dest))
    assert code == 0 and "copied 12" in out
    for p in SHIPPED.glob("*.toml"):
        assert (dest / p.name).read_bytes() == p.read_bytes()
    (dest / "fig2a.toml").write_text("edited")
    code, _, err = _run(capsys, "examples", "--copy", str(dest))
    assert code == 2 and "already there" in err and (dest / "fig2a.toml").read_text() == "edited"
    assert _run(capsys, "examples", "--copy", str(dest), "--force")[0] == 0
    assert (dest / "fig2a.toml").read_bytes() == (SHIPPED / "fig2a.toml").read_bytes()


def test_copy_onto_a_file_names_the_flag(capsys, tmp_path):
    f = tmp_path / "taken"
    f.write_text("")
    code, _, err = _run(capsys, "examples", "--copy", str(f))
    assert code == 2 and f"--copy {f}: exists and is not a folder" in err and "--out" not in err
    code, out, err = _run(capsys, "examples", "--copy", "")
    assert code == 2 and "--copy: an empty path" in err and "copied" not in out


def test_run_by_name(capsys, tmp_path, monkeypatch):
    code, out, _ = _run(capsys, "run", "fig5a", "--out", str(tmp_path), "--no-plot")
    assert code == 0 and (tmp_path / "fig5a.csv").exists() and "theorem:        4.1" in out
    assert _run(capsys, "predict", "fig10a.toml")[0] == 0
    assert _run(capsys, "validate", "fig7", "fig8")[0] == 0


def test_path_wins(capsys, tmp_path, monkeypatch):
    # A file named like a shipped scenario is the one used.
    text = (SHIPPED / "fig2a.toml").read_text().replace('name = "fig2a"', 'name = "local"')
    (tmp_path / "fig5a").write_text(text)
    monkeypatch.chdir(tmp_path)
    code, out, _ = _run(capsys, "predict", "fig5a")
    assert code == 0 and out.startswith("local:") and "theorem:        3.1" in out


@pytest.mark.parametrize("name", ["nothere", "../fig5a", "../scenarios/fig5a", "scenarios/fig5a.toml", "/fig5a"])
def test_unknown_names(capsys, name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(capsys, "run", name, "--out", str(tmp_path))
    assert code == 2 and "no shipped scenario of that name" in err and "fig5a, fig5b" in err
    assert "Traceback" not in err
