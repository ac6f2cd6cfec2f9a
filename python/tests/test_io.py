"""Saving and loading results (res.save, sc.load_result) and to_xarray."""

import dataclasses
import io
import json
import os
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import satcons as sc

SCEN = Path(__file__).resolve().parents[1] / "satcons" / "scenarios"


def _same(a, b):
    """Equal bit for bit (arrays: dtype, shape and every byte, NaN included)."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and \
            (a.tobytes() == b.tobytes() if a.dtype.kind != "O" else a.tolist() == b.tolist())
    if isinstance(a, sc.DenseSolution):
        return isinstance(b, sc.DenseSolution) and a.__reduce__()[1][0] == b.__reduce__()[1][0] and \
            all(_same(x, y) for x, y in zip(a.__reduce__()[1][1:], b.__reduce__()[1][1:]))
    if isinstance(a, float) and np.isnan(a):
        return isinstance(b, float) and np.isnan(b)
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(_same(getattr(a, f.name), getattr(b, f.name))
                                          for f in dataclasses.fields(a))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def _single():
    return sc.SingleIntegrator(sc.Graph.erdos_renyi(12, 0.4, seed=3), sc.Saturation(np.linspace(1, 2, 12)))


def _double():
    return sc.DoubleIntegrator(sc.Graph.ring(5), sc.Saturation(1.0))


@pytest.mark.parametrize("kind", ["single", "double", "schedule"])
@pytest.mark.parametrize("dense", [False, True])
def test_simulation_round_trip(tmp_path, kind, dense):
    if kind == "single":
        m, x0 = _single(), np.linspace(-3, 4, 12)
    elif kind == "double":
        m, x0 = _double(), np.r_[np.linspace(-1, 1, 5), np.linspace(2, -1, 5)]
    else:
        m, x0 = sc.SingleIntegrator(sc.Schedule.paper_section_6_2(), sc.Saturation(1.0)), [3.0, -1.0, 0.5, 2.0]
    res = sc.simulate(m, x0, (0, 7.5), dense_output=dense, rtol=1e-8)
    path = tmp_path / "r.npz"
    res.save(path)
    back = sc.load_result(path)
    assert type(back) is sc.SimulationResult
    # Every field, whatever fields the class has, comes back as it was.
    for f in dataclasses.fields(sc.SimulationResult):
        assert _same(getattr(res, f.name), getattr(back, f.name)), f.name
    assert back.model == m and back.options == res.options and back.warnings == res.warnings
    assert back.consensus() == res.consensus() and back.spread() == res.spread()
    if dense:
        ts = np.linspace(0, 7.5, 37)
        assert back.sol(ts).tobytes() == res.sol(ts).tobytes()


def test_suffix_and_compress(tmp_path):
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 2))
    res.save(tmp_path / "plain", compress=True)
    assert _same(sc.load_result(tmp_path / "plain.npz").y, res.y)
    with pytest.raises(sc.OptionError, match="compress"):
        res.save(tmp_path / "x.npz", compress="yes")


def test_nonfinite_and_failed_run(tmp_path):
    m = sc.SingleIntegrator(sc.Graph.path(3), sc.Identity())
    res = sc.simulate(m, [1e308, -1e308, 1e308], (0, 1e3), max_steps=5)
    res.save(tmp_path / "f.npz")
    back = sc.load_result(tmp_path / "f.npz")
    assert back.status == res.status and _same(back.y, res.y) and back.invariants.keys() == res.invariants.keys()


def test_sweep_and_domain_round_trip(tmp_path):
    m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 40, box=(-3, 3), progress=False, seed=2)
    d.save(tmp_path / "d.npz")
    d.sweep.save(tmp_path / "s.npz")
    back = sc.load_result(tmp_path / "d.npz")
    sw = sc.load_result(tmp_path / "s.npz")
    assert type(back) is sc.DomainResult and type(sw) is sc.SweepResult
    assert _same(back, d) and _same(sw, d.sweep) and sw == d.sweep
    assert back.agreement() == d.agreement() and back.model == m and back.bounds == d.bounds
    # Each row's x0 repeats its run.
    k = 7
    again = sc.simulate(m, sw.x0[k])
    assert again.consensus().value == sw.verdict[k]


def test_interrupted_sweep_round_trip(tmp_path):
    from satcons._sweep import _not_run

    part = _not_run(np.zeros((3, 2)))
    part.save(tmp_path / "p.npz")
    back = sc.load_result(tmp_path / "p.npz")
    assert back.interrupted and back.n_cancelled == 3 and _same(back, part)


# ----------------------------------------------------------- bad files


@pytest.fixture
def saved(tmp_path):
    res = sc.simulate(_double(), np.r_[np.linspace(-1, 1, 5), np.linspace(2, -1, 5)], (0, 3), dense_output=True)
    path = tmp_path / "good.npz"
    res.save(path)
    return path


def _rewrite(src, dst, change):
    """Copies the archive ``src`` to ``dst`` with ``change(members)`` applied
    to the dict of member name -> bytes."""
    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    change(members)
    with zipfile.ZipFile(dst, "w") as z:
        for n, b in members.items():
            z.writestr(n, b)
    return dst


def _npy(a):
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=True)
    return buf.getvalue()


def _header(members):
    return json.loads(np.load(io.BytesIO(members["satcons.json.npy"])).tobytes())


def _set_header(members, h):
    members["satcons.json.npy"] = _npy(np.frombuffer(json.dumps(h).encode(), dtype=np.uint8))


def test_not_our_files(tmp_path):
    (tmp_path / "a.txt").write_text("hello")
    np.save(tmp_path / "b.npy", np.arange(3))
    np.savez(tmp_path / "c.npz", t=np.arange(3))
    (tmp_path / "d.npz").write_bytes(os.urandom(300))
    for name, msg in [("a.txt", "not a satcons result"), ("b.npy", "single numpy array"),
                      ("c.npz", "no satcons.json"), ("d.npz", "not a satcons result"), ("nope.npz", "no such file"),
                      (".", "folder")]:
        with pytest.raises(sc.SatconsError, match=msg):
            sc.load_result(tmp_path / name)


def test_pickle_is_never_run(tmp_path):
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    (tmp_path / "evil.npz").write_bytes(pickle.dumps(Evil()))
    with pytest.raises(sc.SatconsError):
        sc.load_result(tmp_path / "evil.npz")
    # An object array inside an otherwise good archive.
    good = tmp_path / "g.npz"
    sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 1)).save(good)
    arr = np.empty(1, dtype=object)
    arr[0] = Evil()
    bad = _rewrite(good, tmp_path / "e2.npz", lambda m: m.__setitem__("t.npy", _npy(arr)))
    with pytest.raises(sc.SatconsError, match="objects"):
        sc.load_result(bad)
    assert not marker.exists()


def test_truncated(saved, tmp_path):
    data = saved.read_bytes()
    for cut in (10, len(data) // 3, len(data) // 2, len(data) - 30):
        p = tmp_path / f"cut{cut}.npz"
        p.write_bytes(data[:cut])
        with pytest.raises(sc.SatconsError):
            sc.load_result(p)


def test_tampered(saved, tmp_path):
    def header_edit(f):
        def change(m):
            h = _header(m)
            f(h)
            _set_header(m, h)
        return change

    fields = lambda h: h["value"]["fields"]  # noqa: E731
    cases = {
        "not JSON": lambda m: m.__setitem__("satcons.json.npy", _npy(np.frombuffer(b"{oops", np.uint8))),
        "does not describe": header_edit(lambda h: h.update(format="other")),
        "version 99": header_edit(lambda h: h.update(version=99)),
        "no field": header_edit(lambda h: fields(h).update(colour="blue")),
        "cannot be rebuilt": header_edit(lambda h: fields(h).pop("t")),
        "missing array": header_edit(lambda h: fields(h).update(y={"array": "../etc/passwd"})),
        "unknown model kind": header_edit(lambda h: fields(h)["model"]["model"].update(kind="os.system")),
        "unknown value": header_edit(lambda h: fields(h).update(status={"eval": "1"})),
        "y should have shape": lambda m: m.__setitem__("y.npy", _npy(np.zeros((3, 2)))),
        "x_final' has dtype complex": lambda m: m.__setitem__("x_final.npy", _npy(np.zeros(10, dtype=np.complex128))),
        "the model cannot be rebuilt": lambda m: m.__setitem__(
            "model.json.npy", _npy(np.frombuffer(b'{"graph": 1}', np.uint8))),
        "dense output cannot be rebuilt": lambda m: m.__setitem__(
            "sol.coefficients.npy", _npy(np.zeros(3))),
        "status = 3 is not a status": header_edit(lambda h: fields(h).update(status=3)),
        "kind 'SweepResult' is not the class": header_edit(lambda h: h.update(kind="SweepResult")),
        "options lacks rtol": header_edit(lambda h: fields(h)["options"]["dict"].pop("rtol")),
        "options are not valid": header_edit(lambda h: fields(h)["options"]["dict"].update(rtol=5.0)),
        "nfev = -1 is not a count": header_edit(lambda h: fields(h).update(nfev=-1)),
        "success = False is not what status": header_edit(lambda h: fields(h).update(success=False)),
        "t_span = \\('a', 'b'\\)": header_edit(lambda h: fields(h).update(t_span={"tuple": ["a", "b"]})),
        "warnings = \\[1\\] is not a list of strings": header_edit(lambda h: fields(h).update(warnings=[1])),
        "damaged header": lambda m: m.__setitem__("t.npy", b"\x93NUMPY garbage"),
    }
    for k, (msg, change) in enumerate(cases.items()):
        p = _rewrite(saved, tmp_path / f"t{k}.npz", change)
        with pytest.raises(sc.SatconsError, match=msg):
            sc.load_result(p)


def test_parts_that_contradict_each_other(tmp_path):
    # A dense output of 3 components in a result of 4 agents.
    m4 = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    m3 = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    sc.simulate(m4, [1.0, -1.0, 0.5, 0.0], (0, 1), dense_output=True).save(tmp_path / "four.npz")
    sc.simulate(m3, [1.0, -1.0, 0.5], (0, 1), dense_output=True).save(tmp_path / "three.npz")
    with zipfile.ZipFile(tmp_path / "three.npz") as z:
        sol3 = {n: z.read(n) for n in z.namelist() if n.startswith("sol.")}
    def mix(m):
        m.update(sol3)
        h = _header(m)
        h["value"]["fields"]["sol"]["dense"]["dim"] = 3
        _set_header(m, h)
    p = _rewrite(tmp_path / "four.npz", tmp_path / "mixed.npz", mix)
    with pytest.raises(sc.SatconsError, match="dense output has 3 components, the model 4"):
        sc.load_result(p)
    # A sweep with junk verdicts, and a domain result with bounds as strings.
    d = sc.domain_of_attraction(m4, 6, box=(-2, 2), seed=1, t_span=(0, 5), progress=False)
    d.save(tmp_path / "d.npz")

    def verdicts(m):
        v = np.array(["maybe"] * 6)
        m["sweep.verdict.npy"] = _npy(v)
    with pytest.raises(sc.SatconsError, match="verdict\\[0\\] = 'maybe'"):
        sc.load_result(_rewrite(tmp_path / "d.npz", tmp_path / "d1.npz", verdicts))

    def bounds(m):
        h = _header(m)
        h["value"]["fields"]["bounds"] = {"tuple": ["lo", "hi"]}
        _set_header(m, h)
    with pytest.raises(sc.SatconsError, match="bounds"):
        sc.load_result(_rewrite(tmp_path / "d.npz", tmp_path / "d2.npz", bounds))


def _deflated_with_warnings(saved, p, count):
    """``saved`` rewritten, deflated, with ``count`` empty lists as its
    warnings: a small file whose header parses into many objects."""
    def bomb(m):
        h = _header(m)
        h["value"]["fields"]["warnings"] = [[]] * count
        _set_header(m, h)
    with zipfile.ZipFile(saved) as z:
        members = {n: z.read(n) for n in z.namelist()}
    bomb(members)
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for n, b in members.items():
            z.writestr(n, b)
    return p


def test_a_header_above_the_cap_is_refused_unread(saved, tmp_path):
    # A few hundred KB of deflated JSON that inflates to 12 MB: refused from
    # the zip's stated size, naming the member and the cap, before parsing.
    p = _deflated_with_warnings(saved, tmp_path / "bomb.npz", 3_000_000)
    assert p.stat().st_size < 1_000_000
    with pytest.raises(sc.SatconsError, match=r"'satcons.json' holds more than .*4.0 MiB.* the cap"):
        sc.load_result(p)


def test_a_header_whose_stated_size_lies_is_read_only_up_to_the_cap(saved, tmp_path, monkeypatch):
    # The central directory says 1000 bytes; the member inflates to 12 MB.
    # Whatever zipfile would return, at most cap + 1 bytes are asked for.
    p = _deflated_with_warnings(saved, tmp_path / "liar.npz", 3_000_000)
    with zipfile.ZipFile(p) as z:
        info = z.getinfo("satcons.json.npy")
        real = info.file_size
    data = bytearray(p.read_bytes())
    # (signature, offset of the name's length, of the name, of the uncompressed size)
    for sig, len_at, name_at, size_at in ((b"PK\x03\x04", 26, 30, 22), (b"PK\x01\x02", 28, 46, 24)):
        at = data.find(sig)
        while at != -1:
            n = int.from_bytes(data[at + len_at:at + len_at + 2], "little")
            if data[at + name_at:at + name_at + n] == b"satcons.json.npy":
                assert int.from_bytes(data[at + size_at:at + size_at + 4], "little") == real
                data[at + size_at:at + size_at + 4] = (1000).to_bytes(4, "little")
            at = data.find(sig, at + 4)
    p.write_bytes(bytes(data))
    asked = []
    real_read = zipfile.ZipExtFile.read

    def read(self, n=-1):
        asked.append(n)
        return real_read(self, n)
    monkeypatch.setattr(zipfile.ZipExtFile, "read", read)
    with pytest.raises(sc.SatconsError, match="satcons.json"):
        sc.load_result(p)
    from satcons._io import JSON_MAX, NPY_HEAD_MAX
    assert asked and all(0 <= n <= JSON_MAX + NPY_HEAD_MAX + 1 for n in asked), asked


def test_a_header_below_the_cap_is_held_to_the_budget(saved, tmp_path):
    # Below the cap, parsing is still charged to the memory budget first.
    p = _deflated_with_warnings(saved, tmp_path / "bomb.npz", 900_000)
    try:
        sc.set_memory_budget(100 * 2**20)
        with pytest.raises(sc.SatconsError, match="parsing 'satcons.json'.*memory budget"):
            sc.load_result(p)
    finally:
        sc.set_memory_budget(None)


def test_every_theorem_predict_names_is_one_a_domain_result_may_hold():
    from satcons._api import THEOREMS

    ring, path = sc.Graph.ring(4), sc.Graph.from_edges(4, [(0, 1), (1, 2), (2, 3), (3, 0)], directed=True)
    asym = sc.AsymmetricSaturation(-1.0, 2.0)
    models = [sc.SingleIntegrator(ring, sc.Saturation(1.0)), sc.SingleIntegrator(path, sc.Saturation(1.0)),
              sc.SingleIntegrator(ring, asym), sc.SingleIntegrator(path, asym),
              sc.DoubleIntegrator(ring, sc.Saturation(1.0)),
              sc.SingleIntegrator(sc.Schedule.paper_section_6_2(), sc.Saturation(1.0))]
    named = {sc.predict(m, np.linspace(-0.5, 0.5, m.dim)).theorem for m in models}
    assert named - {None} <= set(THEOREMS) and len(named - {None}) >= 5, named


@pytest.mark.parametrize("labels", [
    [f"agent {i}" for i in range(5000)], list(range(-2500, 2500)),
    [("a", i) if i % 2 else i for i in range(5000)], [f"x{i}\0" for i in range(3000)]])
def test_long_label_lists_round_trip_and_keep_the_header_small(tmp_path, labels):
    m = sc.SingleIntegrator(sc.Graph.ring(len(labels)), sc.Saturation(1.0)).with_labels(labels)
    res = sc.simulate(m, np.linspace(-1, 1, len(labels)), (0, 0.1))
    res.save(tmp_path / "r.npz")
    back = sc.load_result(tmp_path / "r.npz")
    assert list(back.model.labels) == labels
    with zipfile.ZipFile(tmp_path / "r.npz") as z:
        size = z.getinfo("satcons.json.npy").file_size
    plain = all(isinstance(v, str) and not v.endswith("\0") for v in labels) or all(isinstance(v, int) for v in labels)
    assert (size < 20_000) == plain, size


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifos_are_refused_without_blocking(tmp_path):
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 1))
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    with pytest.raises(sc.SatconsError, match="FIFO"):
        sc.load_result(fifo)
    with pytest.raises(sc.SatconsError, match="FIFO"):
        res.save(fifo)


def test_paths_of_other_types(tmp_path):
    with pytest.raises(sc.SatconsError, match="no such file"):
        sc.load_result(b"missing")
    with pytest.raises(sc.SatconsError, match="path must be"):
        sc.load_result(3)
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 1))
    res.save(os.fsencode(tmp_path / "b.npz"))
    assert _same(sc.load_result(os.fsencode(tmp_path / "b.npz")).y, res.y)


def test_altered_values_are_refused(saved, tmp_path):
    with np.load(saved, allow_pickle=False) as z:
        t, y = z["t"], z["y"]

    def put(name, a):
        return lambda m: m.__setitem__(name + ".npy", _npy(a))

    late = t.copy()
    late[-1] += 1.0
    backwards = t.copy()
    backwards[1] = backwards[0]
    holey = y.copy()
    holey[0, 1] = np.nan
    moved = y.copy()
    moved[:, -1] += 1.0
    cases = {
        r"t\[1\] = .* does not come after t\[0\]": put("t", backwards),
        r"t\[2\] is not finite": put("t", np.where(np.arange(t.size) == 2, np.inf, t)),
        "after t_final": put("t", late),
        "y holds values that are not finite": put("y", holey),
        "x_final is not the last output": put("y", moved),
    }
    for k, (msg, change) in enumerate(cases.items()):
        p = _rewrite(saved, tmp_path / f"v{k}.npz", change)
        with pytest.raises(sc.SatconsError, match=msg):
            sc.load_result(p)
    assert sc.load_result(saved).t.size == t.size


def test_sizes_checked_before_reading(saved):
    old = sc.memory_budget()
    try:
        sc.set_memory_budget(200)
        with pytest.raises(sc.SatconsError, match="memory budget"):
            sc.load_result(saved)
    finally:
        sc.set_memory_budget(None)
    assert sc.memory_budget() >= old or sc.memory_budget() > 0


def test_huge_shape_in_header(saved, tmp_path):
    # An .npy header claiming 10^15 floats over a few bytes of data.
    hdr = b"{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000000,), }"
    hdr = hdr + b" " * (118 - len(hdr)) + b"\n"
    fake = b"\x93NUMPY\x01\x00" + len(hdr).to_bytes(2, "little") + hdr + b"\0" * 64
    p = _rewrite(saved, tmp_path / "huge.npz", lambda m: m.__setitem__("t.npy", fake))
    with pytest.raises(sc.SatconsError, match="memory budget"):
        sc.load_result(p)


# ----------------------------------------------------------- xarray


def test_to_xarray():
    xr = pytest.importorskip("xarray")
    m = _double()
    x0 = np.r_[np.linspace(-1, 1, 5), np.linspace(2, -1, 5)]
    res = sc.simulate(m, x0, (0, 3), t_eval=np.linspace(0, 3, 31))
    ds = res.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["x"].dims == ("time", "agent") and ds["x"].shape == (31, 5)
    assert ds["x"].values.tobytes() == np.ascontiguousarray(res.y[:5].T).tobytes()
    assert ds["v"].values.tolist() == res.y[5:].T.tolist()
    assert ds["x0"].values.tolist() == x0[:5].tolist() and ds["v0"].values.tolist() == x0[5:].tolist()
    assert ds["time"].values.tolist() == res.t.tolist() and ds["agent"].values.tolist() == list(range(5))
    assert ds.attrs["status"] == res.status and ds.attrs["nfev"] == res.nfev
    assert json.loads(ds.attrs["options"])["rtol"] == res.options["rtol"]
    assert float(ds["x"].sel(agent=2).isel(time=-1)) == res.y[2, -1]


def test_to_xarray_without_xarray():
    code = ("import sys; sys.modules['xarray'] = None\n"
            "import satcons as sc\n"
            "m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))\n"
            "r = sc.simulate(m, [1, 2, 3, 4])\n"
            "try:\n    r.to_xarray()\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ)
    assert "pip install 'satcons[xarray]'" in out.stdout, out.stderr


# ----------------------------------------------------------- command line


def test_cli_domain_writes_x0(tmp_path):
    from satcons.cli import main

    assert main(["domain", str(SCEN / "fig7.toml"), "--samples", "6", "--seed", "3", "--out", str(tmp_path)]) == 0
    assert not (tmp_path / "fig7_domain.parquet").exists()
    lines = (tmp_path / "fig7_domain.csv").read_text().splitlines()
    head = lines[0].split(",")
    cols = {h: [r.split(",")[k] for r in lines[1:]] for k, h in enumerate(head)}
    m = sc.load_scenario(SCEN / "fig7.toml").model
    names = [f"x0_{i}" for i in range(m.n)] + [f"v0_{i}" for i in range(m.n)]
    assert all(n in cols for n in names)
    # Each row, run again from its columns, repeats its verdict and value.
    sc_ = sc.load_scenario(SCEN / "fig7.toml")
    opts = {k: v for k, v in sc_.options.items() if k != "t_eval"}
    for r in range(6):
        x0 = np.array([float(cols[n][r]) for n in names])
        res = sc.simulate(m, x0, sc_.t_span, **opts)
        assert res.consensus().value == cols["verdict"][r]
        assert res.decision_value() == pytest.approx(float(cols["decision_value"][r]), rel=1e-9)


def test_cli_run_npz_loads(tmp_path):
    from satcons.cli import main

    assert main(["run", str(SCEN / "fig6b.toml"), "--out", str(tmp_path), "--format", "npz", "--no-plot"]) == 0
    res = sc.load_result(tmp_path / "fig6b.npz")
    assert res.model == sc.load_scenario(SCEN / "fig6b.toml").model and res.success


def test_random_damage_gives_satcons_error(saved, tmp_path):
    """Random byte changes and cuts: every load either succeeds (the change
    hit nothing that matters) or raises SatconsError, never anything else."""
    data = saved.read_bytes()
    rng = np.random.default_rng(7)
    p = tmp_path / "damaged.npz"
    outcomes = {"ok": 0, "error": 0}
    for k in range(400):
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            b[int(rng.integers(len(b)))] = int(rng.integers(256))
        if k % 3 == 0:
            b = b[: int(rng.integers(len(b)))]
        p.write_bytes(bytes(b))
        try:
            back = sc.load_result(p)
        except sc.SatconsError:
            outcomes["error"] += 1
        else:
            outcomes["ok"] += 1
            assert isinstance(back, sc.SimulationResult)
    assert outcomes["error"] > 300


def test_a_nan_label_is_refused_when_saving(tmp_path):
    m = sc.SingleIntegrator(sc.Graph.ring(4).with_labels([float("nan"), 1, 2, 3]), sc.Saturation(1.0))
    res = sc.simulate(m, [0.1, -0.2, 0.3, 0.0], (0.0, 1.0))
    with pytest.raises(sc.SatconsError, match="JSON"):
        res.save(tmp_path / "nan.npz")


def test_save_and_load_agree_on_the_path(tmp_path):
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 2))
    # A path ending in .npz is written as given; no suffix gets .npz, and
    # loading finds it under either name.
    res.save(tmp_path / "a.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz"]
    res.save(tmp_path / "b")
    assert (tmp_path / "b.npz").exists() and not (tmp_path / "b").exists()
    for name in ("a.npz", "b", "b.npz"):
        assert _same(sc.load_result(tmp_path / name).y, res.y)
    # Any other suffix is refused, naming the supported one, and writes nothing.
    for name in ("x.csv", "x.parquet", "dir.v2/x.txt"):
        with pytest.raises(sc.SatconsError, match=r"'\.(csv|parquet|txt)' .* ending in \.npz"):
            res.save(tmp_path / name)
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "x.csv.npz").exists()
    # Files earlier versions wrote as NAME.npz for save(NAME) still load by NAME.
    (tmp_path / "b.npz").rename(tmp_path / "old.csv.npz")
    assert _same(sc.load_result(tmp_path / "old.csv").y, res.y)
    # A file of another name is read as it is (and judged by its content).
    (tmp_path / "a.npz").rename(tmp_path / "renamed.dat")
    assert _same(sc.load_result(tmp_path / "renamed.dat").y, res.y)
    with pytest.raises(sc.SatconsError, match="no such file"):
        sc.load_result(tmp_path / "missing.csv")


def test_saving_to_a_folder_is_refused(tmp_path):
    """A folder, existing or named with a trailing separator, is refused
    with the file name to give instead; nothing is written beside it (numpy
    alone would write FOLDER.npz next to the folder)."""
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 2))
    (tmp_path / "out").mkdir()
    for target in (tmp_path / "out", str(tmp_path / "out") + os.sep, str(tmp_path / "new") + os.sep):
        with pytest.raises(sc.SatconsError, match=r"it is a folder, not a file name; give a file path such as "
                                                  r"'.*result\.npz'"):
            res.save(target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert list((tmp_path / "out").iterdir()) == []
    with pytest.raises(sc.SatconsError, match="empty path"):
        res.save("")
    res.save(tmp_path / "out" / "r")
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["r.npz"]


# ----------------------------------------------------------- file objects


def test_file_objects_round_trip(tmp_path):
    """A binary file object is written and read as np.savez and np.load do:
    from its current position, left open, no suffix rule."""
    m = sc.SingleIntegrator(sc.Schedule.paper_section_6_2(), sc.Saturation(1.0))
    res = sc.simulate(m, [3.0, -1.0, 0.5, 2.0], (0, 7.5), dense_output=True)
    buf = io.BytesIO()
    res.save(buf)
    assert not buf.closed and buf.tell() == len(buf.getvalue()) > 0
    buf.seek(0)
    back = sc.load_result(buf)
    assert not buf.closed and _same(back, res)
    # The same bytes as the file a path gets.
    res.save(tmp_path / "r.npz")
    assert _same(sc.load_result(io.BytesIO((tmp_path / "r.npz").read_bytes())), res)
    # After other data in the same stream, compressed; a sweep too.
    d = sc.domain_of_attraction(sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0)), 8, box=(-3, 3),
                                progress=False, seed=2)
    buf = io.BytesIO(b"header bytes")
    buf.seek(0, io.SEEK_END)
    start = buf.tell()
    d.sweep.save(buf, compress=True)
    buf.seek(start)
    assert _same(sc.load_result(buf), d.sweep)
    # Files from open(): any name, since the caller named and opened them.
    with open(tmp_path / "domain.bin", "wb") as f:
        d.save(f)
    with open(tmp_path / "domain.bin", "rb") as f:
        assert _same(sc.load_result(f), d)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["domain.bin", "r.npz"]


class _Stream(io.RawIOBase):
    """A readable stream that cannot seek, as a pipe or socket is."""

    def __init__(self, data):
        self.data = io.BytesIO(data)

    def readable(self):
        return True

    def readinto(self, b):
        return self.data.readinto(b)


def test_file_objects_refused_with_a_reason(tmp_path):
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 1))
    buf = io.BytesIO()
    res.save(buf)
    data = buf.getvalue()
    with pytest.raises(sc.SatconsError, match="not seekable.*io.BytesIO"):
        sc.load_result(_Stream(data))
    with pytest.raises(sc.SatconsError, match="text mode.*'wb'"):
        res.save(io.StringIO())
    with open(tmp_path / "t.txt", "w") as f:
        with pytest.raises(sc.SatconsError, match=r"t\.txt: it is open in text mode.*'wb'"):
            res.save(f)
    with open(tmp_path / "t.txt", "r") as f:
        with pytest.raises(sc.SatconsError, match="text mode.*'rb'"):
            sc.load_result(f)
    closed = io.BytesIO(data)
    closed.close()
    with pytest.raises(sc.SatconsError, match="BytesIO object: it is closed"):
        sc.load_result(closed)
    with open(tmp_path / "r.npz", "wb") as f:
        f.write(data)
    with open(tmp_path / "r.npz", "rb") as f:
        with pytest.raises(sc.SatconsError, match="not writable"):
            res.save(f)
    with open(tmp_path / "r.npz", "wb") as f:
        with pytest.raises(sc.SatconsError, match="not readable"):
            sc.load_result(f)
    with pytest.raises(sc.SatconsError, match="path must be a str, an os.PathLike or a binary file object"):
        res.save(3)


def test_file_objects_keep_every_check(saved, tmp_path):
    """What a path's file is checked for, a file object's bytes are too:
    damage, tampering, the size of members and the memory budget."""
    data = saved.read_bytes()
    for cut in (10, len(data) // 2, len(data) - 30):
        with pytest.raises(sc.SatconsError, match="BytesIO object"):
            sc.load_result(io.BytesIO(data[:cut]))
    buf = io.BytesIO()
    np.save(buf, np.arange(3))
    buf.seek(0)
    with pytest.raises(sc.SatconsError, match="single numpy array"):
        sc.load_result(buf)
    p = _rewrite(saved, tmp_path / "obj.npz", lambda m: m.__setitem__("y.npy", _npy(np.zeros((3, 2)))))
    with pytest.raises(sc.SatconsError, match="y should have shape"):
        sc.load_result(io.BytesIO(p.read_bytes()))
    hdr = b"{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000000,), }"
    hdr = hdr + b" " * (118 - len(hdr)) + b"\n"
    fake = b"\x93NUMPY\x01\x00" + len(hdr).to_bytes(2, "little") + hdr + b"\0" * 64
    p = _rewrite(saved, tmp_path / "huge.npz", lambda m: m.__setitem__("t.npy", fake))
    with pytest.raises(sc.SatconsError, match="memory budget"):
        sc.load_result(io.BytesIO(p.read_bytes()))
    try:
        sc.set_memory_budget(200)
        with pytest.raises(sc.SatconsError, match="memory budget"):
            sc.load_result(io.BytesIO(data))
    finally:
        sc.set_memory_budget(None)
    assert isinstance(sc.load_result(io.BytesIO(data)), sc.SimulationResult)


def test_a_header_that_inflates_is_held_to_the_budget_in_a_file_object(saved):
    with zipfile.ZipFile(saved) as z:
        members = {n: z.read(n) for n in z.namelist()}
    h = _header(members)
    h["value"]["fields"]["warnings"] = [[]] * 900_000
    _set_header(members, h)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for n, b in members.items():
            z.writestr(n, b)
    buf.seek(0)
    try:
        sc.set_memory_budget(100 * 2**20)
        with pytest.raises(sc.SatconsError, match="parsing 'satcons.json'.*memory budget"):
            sc.load_result(buf)
    finally:
        sc.set_memory_budget(None)


def test_the_opener_refuses_a_link_that_appears_after_the_check(tmp_path, monkeypatch):
    # O_NOFOLLOW: a symlink put at the path between the lstat and the open
    # is refused by the open itself; its target is never created.
    from satcons import _io

    os.symlink(tmp_path / "outside", tmp_path / "r.npz")
    monkeypatch.setattr(_io, "_check_output", lambda p, replace_link=False: False)
    with pytest.raises(sc.SatconsError, match="r.npz"):
        _io._open_output(str(tmp_path / "r.npz"))
    assert not (tmp_path / "outside").exists()


def test_save_overwrites_a_regular_file_and_refuses_a_link(tmp_path):
    res = sc.simulate(_single(), np.linspace(-3, 4, 12), (0, 1))
    (tmp_path / "r.npz").write_bytes(b"old")
    res.save(tmp_path / "r.npz")
    assert sc.load_result(tmp_path / "r.npz").nfev == res.nfev
    os.symlink(tmp_path / "r.npz", tmp_path / "link.npz")
    with pytest.raises(sc.SatconsError, match="link.npz: it is a symlink"):
        res.save(tmp_path / "link.npz")

