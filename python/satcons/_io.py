"""Saving and loading results: :meth:`SimulationResult.save`,
:meth:`SweepResult.save`, :meth:`DomainResult.save` and :func:`load_result`.

The file is a numpy ``.npz`` archive read with ``allow_pickle=False``:
numeric arrays are stored as arrays, everything else (scalars, strings,
dicts such as ``options`` and ``invariants``, the model) as JSON text. A
pickle could run arbitrary code when loaded; these files hold only data, so
a result from someone else can be opened safely, and any numpy (or any zip
and ``.npy`` reader) can inspect them.

Layout: ``satcons.json`` (UTF-8 bytes as a ``uint8`` array) describes the
result: ``{"format": "satcons-result", "version": 1, "kind": ..., "value":
...}``, where ``value`` is the result's fields, each a JSON value or a tag
naming another member: ``{"array": name}``, ``{"model": name}`` (the model's
JSON, as the compiled core pickles it, and its agent labels) or ``{"dense":
...}`` (a dense output's times and coefficients). The fields are written
generically, so a field added to a result class is saved with no new code.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import warnings
from typing import Any, Dict, Union

import numpy as np

from . import _satcons
from ._repr import bytes_text
from ._satcons import SatconsError

FORMAT = "satcons-result"
VERSION = 1
HEADER = "satcons.json"

PathLike = Union[str, "os.PathLike[str]"]


def _classes() -> Dict[str, type]:
    from ._batch import SweepResult
    from ._api import SimulationResult
    from ._sweep import DomainResult

    return {"SimulationResult": SimulationResult, "SweepResult": SweepResult, "DomainResult": DomainResult}


def _json_bytes(v: Any) -> np.ndarray:
    try:
        text = json.dumps(v, allow_nan=False)
    except (ValueError, TypeError) as e:
        # NaN or infinite values (a NaN agent label, say) have no JSON form.
        raise SatconsError(f"cannot save: a value has no JSON form ({e}); agent labels must be finite "
                           "numbers or strings") from None
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8)


# ---------------------------------------------------------------- labels


def _label_out(v: Any) -> Any:
    """A label as JSON: str, int, float, bool and None as they are, tuples
    tagged; anything else by its ``str`` (with a warning, once)."""
    if v is None or isinstance(v, (str, bool)):
        return v
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, tuple):
        return {"tuple": [_label_out(x) for x in v]}
    raise _Unsavable(type(v).__name__)


class _Unsavable(Exception):
    pass


def _labels_out(labels: Any) -> Any:
    if labels is None:
        return None
    try:
        return [_label_out(v) for v in labels]
    except _Unsavable as e:
        warnings.warn(f"agent labels of type {e} cannot be stored as data; they are saved as their str()",
                      stacklevel=4)
        return [str(v) for v in labels]


def _label_in(v: Any) -> Any:
    if v is None or isinstance(v, (str, bool, int, float)):
        return v
    if isinstance(v, dict) and set(v) == {"tuple"} and isinstance(v["tuple"], list):
        return tuple(_label_in(x) for x in v["tuple"])
    raise SatconsError(f"a label in the file is neither a number, a string nor a tuple: {v!r:.60}")


# --------------------------------------------------------------- writing


class _Writer:
    def __init__(self) -> None:
        self.arrays: Dict[str, np.ndarray] = {}

    def member(self, name: str, a: np.ndarray) -> str:
        key, k = name, 1
        while key in self.arrays or key == HEADER:
            k += 1
            key = f"{name}~{k}"
        self.arrays[key] = a
        return key

    def value(self, v: Any, name: str) -> Any:
        """``v`` as JSON, its arrays and model put aside as members."""
        classes = _classes()
        if dataclasses.is_dataclass(v) and not isinstance(v, type) and type(v).__name__ in classes:
            return {"result": type(v).__name__,
                    "fields": {f.name: self.value(getattr(v, f.name), f"{name}{f.name}.")
                               for f in dataclasses.fields(v)}}
        if isinstance(v, (_satcons.SingleIntegrator, _satcons.DoubleIntegrator)):
            return {"model": self._model(v, name.rstrip("."))}
        if isinstance(v, _satcons.DenseSolution):
            _, (dim, t, c) = v.__reduce__()
            return {"dense": {"dim": int(dim), "t": self.member(name + "t", np.asarray(t)),
                              "coefficients": self.member(name + "coefficients", np.asarray(c))}}
        if isinstance(v, np.ndarray):
            key = name.rstrip(".")
            if v.dtype.kind in "biuf":
                return {"array": self.member(key, v)}
            if v.dtype.kind == "O" and all(isinstance(s, str) for s in v.flat):
                return {"array": self.member(key, v.astype(str) if v.size else np.zeros(v.shape, "U1")),
                        "object": True}
            if v.dtype.kind == "U":
                return {"array": self.member(key, v)}
            raise SatconsError(f"cannot save {key}: an array of dtype {v.dtype}")
        if isinstance(v, (np.bool_, np.integer, np.floating)):
            return self.value(v.item(), name)
        if v is None or isinstance(v, (bool, int, str)):
            return v
        if isinstance(v, float):
            return v if math.isfinite(v) else {"float": repr(v)}
        if isinstance(v, tuple):
            return {"tuple": [self.value(x, f"{name}{k}.") for k, x in enumerate(v)]}
        if isinstance(v, list):
            return [self.value(x, f"{name}{k}.") for k, x in enumerate(v)]
        if isinstance(v, dict):
            if not all(isinstance(k, str) for k in v):
                raise SatconsError(f"cannot save {name.rstrip('.')}: a dict with keys that are not strings")
            return {"dict": {k: self.value(x, f"{name}{k}.") for k, x in v.items()}}
        raise SatconsError(f"cannot save {name.rstrip('.')}: a value of type {type(v).__name__}")

    def _model(self, m: Any, name: str) -> dict:
        labels = getattr(m, "labels", None)
        plain = m.with_labels(None) if labels is not None else m
        _, (kind, text) = plain.__reduce__()
        key = self.member(name + ".json", np.frombuffer(text.encode("utf-8"), dtype=np.uint8))
        return {"kind": kind, "json": key, "labels": _labels_out(labels)}


#: The suffix of result files, the only one ``save`` writes.
SUFFIX = ".npz"


def _save_path(path: PathLike) -> str:
    """Where ``save`` writes: ``path`` when it ends in ``.npz``, ``path``
    with ``.npz`` added when it has no suffix; any other suffix is refused
    (the file is an ``.npz`` archive whatever it is called, and ``load_result``
    reads the name given), and so is a folder (an existing one, or a path
    ending in a separator), rather than writing a file next to it."""
    p = os.fspath(path)
    if isinstance(p, bytes):
        p = os.fsdecode(p)
    if p == "":
        raise SatconsError(f"cannot save to an empty path; give a file path such as 'result{SUFFIX}'")
    seps = (os.sep, os.altsep) if os.altsep else (os.sep,)
    if p.endswith(seps) or os.path.isdir(p):
        raise SatconsError(f"cannot save to {p!r}: it is a folder, not a file name; give a file path such as "
                           f"{os.path.join(p, 'result' + SUFFIX)!r}")
    suffix = os.path.splitext(os.path.basename(p))[1]
    if suffix.lower() == SUFFIX:
        return p
    if suffix == "":
        return p + SUFFIX
    raise SatconsError(f"cannot save to {p}: results are written as {SUFFIX} archives, and {suffix!r} is not "
                       f"that suffix; give a path ending in {SUFFIX} (or with no suffix, to have {SUFFIX} added)")


def save(result: Any, path: PathLike, compress: bool = False) -> None:
    """Writes ``result`` (a SimulationResult, SweepResult or DomainResult) to
    ``path``: a name ending in ``.npz`` as given, a name with no suffix with
    ``.npz`` added (as :func:`load_result` then finds it), any other suffix
    a ``SatconsError`` naming the supported one, and so is a folder."""
    target = _save_path(path)
    w = _Writer()
    value = w.value(result, "")
    header = {"format": FORMAT, "version": VERSION, "kind": type(result).__name__, "value": value}
    arrays = dict(w.arrays)
    arrays[HEADER] = _json_bytes(header)
    try:
        with open(target, "wb") as f:  # a file object: numpy adds no suffix of its own
            (np.savez_compressed if compress else np.savez)(f, **arrays)
    except OSError as e:
        raise SatconsError(f"cannot write {target}: {e.strerror or e}") from None


# --------------------------------------------------------------- reading


class _Reader:
    def __init__(self, npz: Any, path: str) -> None:
        self.npz = npz
        self.path = path
        self.used = 0

    def bad(self, what: str) -> SatconsError:
        return SatconsError(f"{self.path} is not a valid satcons result file: {what}")

    def array(self, key: Any) -> np.ndarray:
        if not isinstance(key, str) or key not in self.npz.files:
            raise self.bad(f"it names a missing array {key!r:.60}")
        self._check_size(key)
        try:
            return self.npz[key]
        except Exception as e:  # noqa: BLE001 - truncated or altered members
            raise self.bad(f"array {key!r} cannot be read ({type(e).__name__}: {e})") from None

    def _check_size(self, key: str) -> None:
        """Reads the member's ``.npy`` header and holds its size (and the
        zip's stated size) to the memory budget before reading the data."""
        zf = self.npz.zip
        try:
            info = zf.getinfo(key + ".npy")
            with zf.open(info) as f:
                version = np.lib.format.read_magic(f)
                read = np.lib.format.read_array_header_1_0 if version == (1, 0) \
                    else np.lib.format.read_array_header_2_0
                shape, _, dtype = read(f)
        except Exception as e:  # noqa: BLE001
            raise self.bad(f"array {key!r} has a damaged header ({type(e).__name__}: {e})") from None
        if dtype.hasobject:
            raise self.bad(f"array {key!r} holds Python objects")
        need = int(np.prod(shape, dtype=object)) * dtype.itemsize
        self.used += max(need, info.file_size)
        budget = _satcons.memory_budget()
        if self.used > budget:
            raise SatconsError(f"{self.path}: loading it needs more than {bytes_text(self.used)}, above the "
                               f"memory budget of {bytes_text(budget)} (sc.set_memory_budget)")

    def json(self, key: str) -> Any:
        a = self.array(key)
        if a.dtype != np.uint8 or a.ndim != 1:
            raise self.bad(f"{key!r} is not UTF-8 text")
        try:
            return json.loads(a.tobytes().decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as e:
            raise self.bad(f"{key!r} is not JSON ({e})") from None

    def value(self, v: Any) -> Any:
        if v is None or isinstance(v, (bool, int, float, str)):
            return v
        if isinstance(v, list):
            return [self.value(x) for x in v]
        if not isinstance(v, dict) or len(v) == 0:
            raise self.bad(f"an unknown value {v!r:.60}")
        if "array" in v:
            a = self.array(v["array"])
            if v.get("object"):
                if a.dtype.kind != "U":
                    raise self.bad(f"array {v['array']!r} should hold strings")
                a = a.astype(object)
            elif a.dtype.kind not in "biufU":
                raise self.bad(f"array {v['array']!r} has dtype {a.dtype}")
            return a
        if len(v) != 1:
            raise self.bad(f"an unknown value {v!r:.60}")
        tag, x = next(iter(v.items()))
        if tag == "float":
            if x not in ("nan", "inf", "-inf"):
                raise self.bad(f"an unknown number {x!r:.30}")
            return float(x)
        if tag == "tuple" and isinstance(x, list):
            return tuple(self.value(e) for e in x)
        if tag == "dict" and isinstance(x, dict):
            return {str(k): self.value(e) for k, e in x.items()}
        if tag == "model" and isinstance(x, dict):
            return self.model(x)
        if tag == "dense" and isinstance(x, dict):
            return self.dense(x)
        raise self.bad(f"an unknown value {v!r:.60}")

    def model(self, d: dict) -> Any:
        kind = d.get("kind")
        if kind not in ("SingleIntegrator", "DoubleIntegrator"):
            raise self.bad(f"an unknown model kind {kind!r:.40}")
        text = self.array(d.get("json"))
        if text.dtype != np.uint8 or text.ndim != 1:
            raise self.bad("the model is not UTF-8 text")
        try:
            m = _satcons._unpickle(kind, text.tobytes().decode("utf-8"))
        except UnicodeDecodeError:
            raise self.bad("the model is not UTF-8 text") from None
        except SatconsError as e:
            raise self.bad(f"the model cannot be rebuilt ({e})") from None
        labels = d.get("labels")
        if labels is not None:
            if not isinstance(labels, list):
                raise self.bad("the labels are not a list")
            m = m.with_labels([_label_in(v) for v in labels])
        return m

    def dense(self, d: dict) -> Any:
        t, c = self.array(d.get("t")), self.array(d.get("coefficients"))
        if t.dtype != np.float64 or c.dtype != np.float64 or t.ndim != 1 or c.ndim != 1:
            raise self.bad("the dense output's parts are not 1-D float64 arrays")
        dim = d.get("dim")
        if not isinstance(dim, int) or isinstance(dim, bool):
            raise self.bad("the dense output's dim is not an integer")
        try:
            return _satcons._dense_from_parts(dim, np.ascontiguousarray(t), np.ascontiguousarray(c))
        except SatconsError as e:
            raise self.bad(f"the dense output cannot be rebuilt ({e})") from None

    def result(self, v: Any) -> Any:
        classes = _classes()
        if not (isinstance(v, dict) and set(v) == {"result", "fields"} and v["result"] in classes
                and isinstance(v["fields"], dict)):
            raise self.bad("its description is not a result")
        cls = classes[v["result"]]
        known = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(v["fields"]) - known)
        if extra:
            raise self.bad(f"{v['result']} has no field(s) {', '.join(map(repr, extra))} "
                           "(written by a newer satcons?)")
        kw = {k: (self.result(x) if isinstance(x, dict) and "result" in x else self.value(x))
              for k, x in v["fields"].items()}
        try:
            out = cls(**kw)
        except TypeError as e:
            raise self.bad(f"{v['result']} cannot be rebuilt ({e})") from None
        _check(out, self.bad)
        return out


def _shape(bad: Any, name: str, a: Any, shape: tuple, kind: str = "f") -> None:
    if not isinstance(a, np.ndarray) or a.shape != shape or a.dtype.kind not in kind:
        got = f"shape {a.shape}, dtype {a.dtype}" if isinstance(a, np.ndarray) else type(a).__name__
        raise bad(f"{name} should have shape {shape}, got {got}")


def _check_trajectory(r: Any, bad: Any) -> None:
    """The values of a simulation fit together as a run writes them: output
    times finite and increasing up to ``t_final``, states finite (a run that
    stopped at a non-finite state keeps only the finite ones before it), and
    the last output is ``x_final`` where the run ended on it."""
    t = r.t
    if not np.isfinite(t).all():
        raise bad(f"t[{int(np.argmin(np.isfinite(t)))}] is not finite")
    if t.size > 1 and not (np.diff(t) > 0).all():
        k = int(np.argmin(np.diff(t) > 0)) + 1
        raise bad(f"t[{k}] = {t[k]} does not come after t[{k - 1}] = {t[k - 1]}")
    if not isinstance(r.t_final, (int, float)) or not math.isfinite(r.t_final):
        raise bad(f"t_final = {r.t_final!r:.30} is not a finite number")
    if t.size and t[-1] > r.t_final:
        raise bad(f"the last output time {t[-1]} is after t_final = {r.t_final}")
    for name, a in (("y", r.y), ("x_final", r.x_final)):
        if not np.isfinite(a).all():
            raise bad(f"{name} holds values that are not finite")
    if t.size and t[-1] == r.t_final and not np.array_equal(r.y[:, -1], r.x_final):
        raise bad("x_final is not the last output, although the run ended at the last output time")


def _check(r: Any, bad: Any) -> None:
    """The loaded fields fit together: every array has the shape and kind
    the others imply."""
    name = type(r).__name__
    if name == "SimulationResult":
        if not isinstance(r.model, (_satcons.SingleIntegrator, _satcons.DoubleIntegrator)):
            raise bad("the result has no model")
        dim = r.model.dim
        if not isinstance(r.t, np.ndarray) or r.t.ndim != 1:
            raise bad("t is not a 1-D array")
        _shape(bad, "t", r.t, r.t.shape)
        _shape(bad, "y", r.y, (dim, len(r.t)))
        _shape(bad, "x_final", r.x_final, (dim,))
        if r.x0 is not None:
            _shape(bad, "x0", r.x0, (dim,))
        _check_trajectory(r, bad)
        if r.sol is not None and not isinstance(r.sol, _satcons.DenseSolution):
            raise bad("sol is not a dense output")
        for k in ("status", "message"):
            if not isinstance(getattr(r, k), str):
                raise bad(f"{k} is not a string")
        for k in ("invariants", "options"):
            if not isinstance(getattr(r, k), dict):
                raise bad(f"{k} is not a dict")
        if not isinstance(r.warnings, list):
            raise bad("warnings is not a list")
    elif name == "SweepResult":
        if not isinstance(r.x0, np.ndarray) or r.x0.ndim != 2:
            raise bad("x0 is not a 2-D array")
        m, dim = r.x0.shape
        _shape(bad, "x_final", r.x_final, (m, dim))
        for f in dataclasses.fields(r):
            a = getattr(r, f.name)
            if f.name in ("x0", "x_final", "interrupted"):
                continue
            kind = "O" if f.name in ("status", "verdict") else "biuf"
            _shape(bad, f.name, a, (m,), kind)
    elif name == "DomainResult":
        if type(r.sweep).__name__ != "SweepResult":
            raise bad("the domain result has no sweep")
        if not isinstance(r.model, (_satcons.SingleIntegrator, _satcons.DoubleIntegrator)):
            raise bad("the result has no model")
        d = r.model.agent_dim
        _shape(bad, "decision_value", r.decision_value, (len(r.sweep),) if d == 1 else (len(r.sweep), d))
        if r.sweep.x0.shape[1] != r.model.dim:
            raise bad(f"the sweep's states have {r.sweep.x0.shape[1]} components, the model {r.model.dim}")


def load_result(path: PathLike) -> Any:
    """Reads the result that ``save`` wrote to ``path``: a :class:`SimulationResult`,
    :class:`SweepResult` or :class:`DomainResult`, as it was saved (arrays
    bit for bit, the model rebuilt through the core's checks, the dense
    output callable again).

    ``path`` is read as given whatever its name; where there is no such
    file, ``path`` with ``.npz`` added is read if it exists (the name
    :meth:`SimulationResult.save` writes for a path with no suffix, and
    earlier versions wrote for any path not ending in ``.npz``).

    The file is opened with ``allow_pickle=False`` and every member is
    checked: a file that is not a satcons result, is truncated or was
    altered raises :class:`SatconsError` saying what is wrong, and arrays are
    held to the memory budget before they are read.

    Example::

        >>> import satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
        >>> res = sc.simulate(m, [1.0, -1.0, 0.5, 0.0], dense_output=True)
        >>> res.save("ring.npz")                       # doctest: +SKIP
        >>> back = sc.load_result("ring.npz")          # doctest: +SKIP
        >>> (back.y == res.y).all(), back.sol(1.0).tolist() == res.sol(1.0).tolist()   # doctest: +SKIP
        (True, True)
    """
    p = os.fspath(path)
    if not os.path.exists(p) and not p.endswith(SUFFIX) and os.path.isfile(p + SUFFIX):
        p += SUFFIX
    try:
        npz = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise SatconsError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise SatconsError(f"{p} is a folder, not a satcons result file") from None
    except OSError as e:
        raise SatconsError(f"cannot read {p}: {e.strerror or e}") from None
    except Exception as e:  # noqa: BLE001 - whatever numpy or zipfile make of a foreign file
        raise SatconsError(f"{p} is not a satcons result file (an .npz written by res.save): {e}") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise SatconsError(f"{p} is a single numpy array, not a satcons result file (an .npz written by res.save)")
    with npz:
        r = _Reader(npz, p)
        try:
            return _read(r, npz, p)
        except SatconsError:
            raise
        except RecursionError:
            raise r.bad("its description nests too deeply") from None
        except Exception as e:  # noqa: BLE001 - a damaged archive fails in zipfile or numpy in many ways
            raise r.bad(f"it is damaged ({type(e).__name__}: {e})") from None


def _read(r: _Reader, npz: Any, p: str) -> Any:
    """The result in the open archive ``npz``, every member checked."""
    if HEADER not in npz.files:
        raise SatconsError(f"{p} is an .npz file but not a satcons result (it has no {HEADER}; "
                           f"its arrays: {', '.join(npz.files[:8])})")
    head = r.json(HEADER)
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        raise r.bad(f"{HEADER} does not describe a satcons result")
    version = head.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise r.bad(f"version {version!r:.20} is not a version")
    if version > VERSION:
        raise SatconsError(f"{p} was written in format version {version}; this satcons reads up to "
                           f"version {VERSION} (upgrade satcons)")
    return r.result(head.get("value"))
