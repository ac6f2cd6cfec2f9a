"""Files named by scenarios: confined to the scenario's folder, regular text
files only, bounded in size, and never quoted in errors."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import satcons as sc

SECRET = "TOP-SECRET-CONTENT"


def scenario_text(path: str) -> str:
    return textwrap.dedent(f"""\
        model = "single"
        t_span = [0.0, 1.0]
        [graph]
        kind = "file"
        path = {path!r}
        [saturation]
        kind = "symmetric"
        levels = 1.0
        [initial]
        kind = "uniform"
        lo = -1
        hi = 1
        """).replace("'", '"')


@pytest.fixture
def folders(tmp_path):
    """``tmp_path/inner`` holds scenarios; ``tmp_path/secret.csv`` is outside it."""
    inner = tmp_path / "inner"
    inner.mkdir()
    (tmp_path / "secret.csv").write_text(f"0,1\n{SECRET},2\n")
    return inner, tmp_path / "secret.csv"


def write_scenario(folder, path: str, name: str = "s.toml"):
    s = folder / name
    s.write_text(scenario_text(path))
    return s


def load_error(scenario, **kw) -> str:
    with pytest.raises(sc.ScenarioError) as e:
        sc.load_scenario(scenario, **kw)
    msg = str(e.value)
    assert SECRET not in msg
    return msg


def test_a_file_inside_the_folder_is_read(folders):
    inner, _ = folders
    (inner / "data").mkdir()
    (inner / "data" / "e.csv").write_text("i,j,w\n0,1,1.0\n1,2,0.5  # a comment\n")
    s = sc.load_scenario(write_scenario(inner, "data/e.csv"))
    assert s.model.n == 3
    assert sc.validate_scenario(write_scenario(inner, "data/e.csv")) == []


def test_path_traversal_is_refused(folders):
    inner, _ = folders
    s = write_scenario(inner, "../secret.csv")
    msg = load_error(s)
    assert "key 'graph.path'" in msg and "leaves the scenario's folder" in msg
    problems = sc.validate_scenario(s)
    assert len(problems) == 1 and "leaves" in problems[0] and SECRET not in problems[0]
    # Deep traversal to a system file: refused the same way, before it is read.
    msg = load_error(write_scenario(inner, "../../../../../../etc/passwd"))
    assert "leaves the scenario's folder" in msg and "root" not in msg


def test_absolute_paths_need_allow_outside(folders):
    inner, secret = folders
    s = write_scenario(inner, str(secret))
    assert "absolute paths are refused" in load_error(s)
    # Opting in reads the file; its parse error gives the line and cell, not the text.
    msg = load_error(s, allow_outside=True)
    assert "line 2, cell 1: not a number" in msg
    assert sc.validate_scenario(s, allow_outside=True) != []
    assert "allow_outside" in load_error(write_scenario(inner, "../secret.csv", "up.toml"))
    (secret.parent / "ok.csv").write_text("0,1\n1,2\n")
    assert sc.load_scenario(write_scenario(inner, "../ok.csv", "ok.toml"), allow_outside=True).model.n == 3


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="needs symbolic links")
def test_symbolic_links_that_escape_are_refused(folders):
    inner, secret = folders
    os.symlink(secret, inner / "link.csv")
    os.symlink(secret.parent, inner / "up")
    for p in ["link.csv", "up/secret.csv"]:
        assert "leaves the scenario's folder" in load_error(write_scenario(inner, p)), p


def load_in_child(scenario, allow_outside=False, timeout=20):
    """Loads a scenario in a child process (a regression that blocks cannot hang the suite)."""
    code = ("import sys, satcons as sc\n"
            "try:\n"
            f"    sc.load_scenario({str(scenario)!r}, allow_outside={allow_outside})\n"
            "    print('LOADED')\n"
            "except sc.SatconsError as e:\n"
            "    print('ERROR', e)\n")
    t = time.monotonic()
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    return r, time.monotonic() - t


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_without_blocking(folders):
    inner, _ = folders
    os.mkfifo(inner / "pipe.csv")
    r, took = load_in_child(write_scenario(inner, "pipe.csv"))
    assert r.returncode == 0 and "ERROR" in r.stdout and "not a regular file" in r.stdout, r.stdout + r.stderr
    assert took < 15
    # The scenario file itself.
    os.mkfifo(inner / "pipe.toml")
    r, _ = load_in_child(inner / "pipe.toml")
    assert "not a regular file" in r.stdout, r.stdout + r.stderr


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_devices_are_refused_even_when_outside_is_allowed(folders):
    inner, _ = folders
    r, _ = load_in_child(write_scenario(inner, "/dev/zero"), allow_outside=True)
    assert "not a regular file" in r.stdout, r.stdout + r.stderr
    r, _ = load_in_child("/dev/zero")
    assert "not a regular file" in r.stdout, r.stdout + r.stderr


def test_binary_files_are_not_text(folders):
    inner, _ = folders
    (inner / "nul.csv").write_bytes(b"\0" * 100_000)
    msg = load_error(write_scenario(inner, "nul.csv"))
    assert "not a text file" in msg and "no agents" not in msg
    (inner / "latin1.csv").write_bytes(b"0,1\n\xe9\xe9,2\n")
    assert "not a text file (invalid UTF-8 on line 2)" in load_error(write_scenario(inner, "latin1.csv"))
    (inner / "nul.toml").write_bytes(b"\0" * 1000)
    assert "not a text file" in load_error(inner / "nul.toml")


def test_oversized_files_are_refused_before_reading(folders):
    inner, _ = folders
    # Sparse files: 2 GB of NUL bytes that take no disk space.
    with open(inner / "huge.csv", "wb") as f:
        f.truncate(2 * 10**9)
    msg = load_error(write_scenario(inner, "huge.csv"))
    assert "above the cap of" in msg and "edge file" in msg and "no agents" not in msg
    with open(inner / "huge.toml", "wb") as f:
        f.truncate(17 * 2**20)
    assert "above the cap of 16777216 bytes for a scenario file" in load_error(inner / "huge.toml")


def test_edge_file_errors_give_places_not_content(folders):
    inner, _ = folders
    (inner / "e.csv").write_text(f"0,1\n1,2\n2,{SECRET}\n")
    assert "line 3, cell 2: not a number" in load_error(write_scenario(inner, "e.csv"))
    (inner / "e.csv").write_text(f"0,1\n{SECRET}" + "x" * 5000 + "\n")
    assert "longer than" in load_error(write_scenario(inner, "e.csv"))
    (inner / "e.csv").write_text("0,1,2,3\n")
    assert "got 4 cell(s)" in load_error(write_scenario(inner, "e.csv"))


def test_missing_and_wrong_arguments(folders):
    inner, _ = folders
    assert "cannot open it" in load_error(inner / "missing.toml")
    assert "not a regular file" in load_error(inner)
    assert "cannot open it" in load_error(write_scenario(inner, "missing.csv"))
    with pytest.raises(sc.SatconsError, match="path"):
        sc.load_scenario(42)
    with pytest.raises(sc.SatconsError, match="path"):
        sc.load_scenario(b"s.toml")
    with pytest.raises(sc.SatconsError, match="allow_outside"):
        sc.load_scenario(write_scenario(inner, "e.csv"), allow_outside="no")
    with pytest.raises(sc.SatconsError, match="allow_outside"):
        sc.validate_scenario(write_scenario(inner, "e.csv"), allow_outside=1)


GENERATOR = """\
model = "single"
t_span = [0.0, 1.0]
[graph]
kind = "generator"
generator = "{gen}"
n = {n}
{extra}
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "uniform"
lo = -1
hi = 1
{output}
"""


def test_sizes_beyond_the_memory_budget_name_their_key(tmp_path):
    s = tmp_path / "ring.toml"
    s.write_text(GENERATOR.format(gen="ring", n=10_000_000, extra="k = 4000000", output=""))
    msg = load_error(s)
    assert "line 7, key 'graph.k'" in msg and "memory budget" in msg
    s.write_text(GENERATOR.format(gen="complete", n=5_000_000, extra="", output=""))
    assert "key 'graph.n'" in load_error(s)
    s.write_text(GENERATOR.format(gen="ring", n=100_000, extra="", output="[output]\nn_points = 1000000"))
    old = sc.memory_budget()
    sc.set_memory_budget(100 * 2**20)
    try:
        msg = load_error(s)
    finally:
        sc.set_memory_budget(None)
    assert "key 'output.n_points'" in msg and "memory budget" in msg, msg
    assert sc.memory_budget() >= min(old, 100 * 2**20)


@pytest.mark.skipif(sys.platform == "win32", reason="needs SIGINT")
def test_ctrl_c_stops_reading_a_large_edge_file(tmp_path):
    # Ten million lines take many seconds to read (the repeated edge is only
    # found once all are read); a SIGINT must stop the read promptly. The
    # child reads again and again, so that the signal finds it reading.
    with open(tmp_path / "e.csv", "w") as f:
        f.write("0,1\n" * 10_000_000)
    s = write_scenario(tmp_path, "e.csv")
    code = ("import satcons as sc\n"
            "print('READY', flush=True)\n"
            "try:\n"
            "    while True:\n"
            "        try:\n"
            f"            sc.load_scenario({str(s)!r})\n"
            "        except sc.SatconsError:\n"
            "            pass\n"
            "except KeyboardInterrupt:\n"
            "    print('INTERRUPTED', flush=True)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "READY"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        sent = time.monotonic()
        out, err = p.communicate(timeout=20)
    finally:
        p.kill()
    assert "INTERRUPTED" in out, out + err
    assert time.monotonic() - sent < 20  # a lost signal loops until the timeout


@pytest.mark.skipif(sys.platform == "win32", reason="needs SIGINT")
def test_ctrl_c_stops_parsing_a_large_scenario(tmp_path):
    # Parsing the TOML cannot poll; the load is abandoned and raises at once.
    edges = ",".join(f"[{i},{i + 1}]" for i in range(400_000))
    s = tmp_path / "big.toml"
    s.write_text(GENERATOR.replace('kind = "generator"\ngenerator = "{gen}"', 'kind = "edges"')
                 .format(n=400_001, extra=f"edges = [{edges}]", output=""))
    code = ("import satcons as sc\n"
            "print('READY', flush=True)\n"
            "try:\n"
            "    while True:\n"
            f"        sc.load_scenario({str(s)!r})\n"
            "except KeyboardInterrupt:\n"
            "    print('INTERRUPTED', flush=True)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "READY"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        sent = time.monotonic()
        out, err = p.communicate(timeout=20)
    finally:
        p.kill()
    assert "INTERRUPTED" in out, out + err
    assert time.monotonic() - sent < 20  # a lost signal loops until the timeout
