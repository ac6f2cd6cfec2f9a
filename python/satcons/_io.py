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
import errno
import io
import json
import math
import os
import stat
import warnings
from typing import IO, TYPE_CHECKING, Any, Dict, Union

import numpy as np

from . import _satcons
from ._repr import bytes_text
from ._satcons import SatconsError

if TYPE_CHECKING:
    from ._api import SimulationResult
    from ._batch import SweepResult
    from ._sweep import DomainResult

FORMAT = "satcons-result"
VERSION = 1
HEADER = "satcons.json"

PathLike = Union[str, "os.PathLike[str]"]

#: Bytes of Python objects that parsing one byte of JSON can build at most
#: (``[[],[],...]``: a 56-byte list and an 8-byte reference for every 3
#: bytes), charged to the memory budget before a JSON member is parsed.
JSON_COST = 32

#: Bytes of text a JSON member (the header, ``satcons.json``) may hold. A
#: header is a few KB (its size does not grow with the arrays; long label
#: lists are arrays of their own); the cap is checked against the zip's
#: stated size and again while inflating, before anything is parsed.
JSON_MAX = 4 * 2**20

#: Bytes an ``.npy`` header may take in front of a JSON member's text.
NPY_HEAD_MAX = 2**16 + 16

#: Agent labels kept in the header; more (all strings, or all integers)
#: are stored as an array member.
LABELS_INLINE = 1000

#: Members a result file may have (a result has a few dozen at most); the
#: zip directory of more is not read.
MAX_MEMBERS = 4096


def _path_arg(path: Any) -> str:
    """``path`` (a str, bytes or os.PathLike) as a str; anything else a
    SatconsError naming the argument."""
    try:
        p = os.fspath(path)
    except TypeError:
        raise SatconsError(f"path must be a str, an os.PathLike or a binary file object, got "
                           f"{type(path).__name__}") from None
    return os.fsdecode(p) if isinstance(p, bytes) else p


def _is_file(obj: Any, method: str) -> bool:
    """``obj`` is a file object to use as it is rather than a path: it is no
    str, bytes or os.PathLike and has ``method`` (``read`` or ``write``), the
    test ``np.load`` and ``np.savez`` make."""
    return not isinstance(obj, (str, bytes, os.PathLike)) and callable(getattr(obj, method, None))


def _file_name(f: Any) -> str:
    """How messages name the file object ``f``: its ``name`` where it has
    one (a file from ``open``), else its type."""
    name = getattr(f, "name", None)
    return name if isinstance(name, str) and name else f"the {type(f).__name__} object"


def _check_file(f: Any, write: bool) -> str:
    """The name of the file object ``f``, refused unless it is open, binary
    and (as far as it says) readable and seekable for loading, writable for
    saving."""
    name = _file_name(f)
    verb = "write" if write else "read"
    if getattr(f, "closed", False):
        raise SatconsError(f"cannot {verb} {name}: it is closed")
    mode = getattr(f, "mode", None)
    if isinstance(f, io.TextIOBase) or (isinstance(mode, str) and "b" not in mode):
        raise SatconsError(f"cannot {verb} {name}: it is open in text mode; result files are binary "
                           f"(open it with {'wb' if write else 'rb'!r})")

    def says(method: str) -> bool:
        fn = getattr(f, method, None)
        if not callable(fn):
            return method != "seekable" or callable(getattr(f, "seek", None))
        try:
            return bool(fn())
        except (OSError, ValueError):
            return False

    need = ("writable",) if write else ("readable", "seekable")
    lacking = [w for w in need if not says(w)]
    if lacking:
        hint = "" if write else (" (a result file is a zip archive, whose directory is at its end; read a "
                                 "stream into io.BytesIO first)")
        raise SatconsError(f"cannot {verb} {name}: it is not {' and '.join(lacking)}{hint}")
    return name


def _not_regular(p: str, mode: int) -> SatconsError:
    what = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else
            "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
            "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
    return SatconsError(f"{p} is {what}, not a regular file: files are read and written as regular files only")


#: Flags of every open: never block (a FIFO is refused by its type before a
#: byte moves), never take a terminal, binary on Windows.
_NONBLOCK = getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_BINARY", 0)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


def _open_fd(p: str, flags: int, write: bool) -> int:
    """``os.open(p, flags)``, its failures a SatconsError naming ``p``."""
    verb = "write" if write else "read"
    try:
        return os.open(p, flags, 0o666)
    except FileNotFoundError:
        raise SatconsError(f"cannot write {p}: its folder does not exist" if write else
                           f"{p}: no such file") from None
    except OSError as e:
        if write and e.errno == errno.ENXIO:  # a FIFO with no reader
            raise SatconsError(f"{p} is a FIFO, not a regular file: files are written as regular files only") from None
        if write and e.errno in (errno.ELOOP, errno.EMLINK, errno.EEXIST):  # a link or file that appeared
            raise SatconsError(f"cannot write {p}: something was put there while it was being written") from None
        raise SatconsError(f"cannot {verb} {p}: {e.strerror or e}") from None


def _regular_file(fd: int, p: str, write: bool) -> Any:
    """The descriptor ``fd`` of ``p`` as a binary file object, refused (and
    closed) unless it is a regular file; for writing it is emptied."""
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise _not_regular(p, mode)
        os.set_blocking(fd, True)
        if write:
            os.ftruncate(fd, 0)
        return os.fdopen(fd, "wb" if write else "rb")
    except BaseException:
        os.close(fd)
        raise


def _check_output(p: str, replace_link: bool = False) -> bool:
    """Refuses what stands at ``p`` unless it is nothing or a regular file:
    a symlink (dangling or not) is refused unless ``replace_link``, and then
    it is the link that is replaced, never its target. True where ``p`` is
    a link to replace. Looked at with ``lstat``, so nothing is followed."""
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return False
    except OSError as e:
        raise SatconsError(f"cannot write {p}: {e.strerror or e}") from None
    if stat.S_ISLNK(st.st_mode):
        if replace_link:
            return True
        raise SatconsError(f"cannot write {p}: it is a symlink, and files are never written through one "
                           "(remove it or choose another name)")
    if not stat.S_ISREG(st.st_mode):
        raise _not_regular(p, st.st_mode)
    return False


def _open_output(p: str, replace_link: bool = False, text: bool = False) -> Any:
    """``p`` opened for writing (binary, or UTF-8 text with ``text``): the
    one opener of every file satcons writes by name (``save``,
    ``StudyResult.to_csv``, the command line's tables, summaries and
    figures). Only a regular file is written: one already there is
    emptied, a new one is created in the folder asked for; a FIFO, folder,
    device or socket is refused, and so is a symlink (see
    :func:`_check_output`; ``O_NOFOLLOW`` also refuses one that appears
    after the check)."""
    flags = os.O_WRONLY | os.O_CREAT | _NOFOLLOW | _NONBLOCK
    if _check_output(p, replace_link):
        try:
            os.unlink(p)
        except OSError as e:
            raise SatconsError(f"cannot replace the symlink {p}: {e.strerror or e}") from None
        flags |= os.O_EXCL
    f = _regular_file(_open_fd(p, flags, write=True), p, write=True)
    return io.TextIOWrapper(f, encoding="utf-8", newline="") if text else f


def _save_png(fig: Any, p: str, dpi: int, replace_link: bool = False) -> None:
    """Writes the matplotlib figure ``fig`` to ``p`` as a PNG, through
    :func:`_open_output` (a file object, so matplotlib opens nothing itself)."""
    with _open_output(p, replace_link) as f:
        try:
            fig.savefig(f, format="png", dpi=dpi)
        except OSError as e:
            raise SatconsError(f"cannot write {p}: {e.strerror or e}") from None


def _open_regular(p: str, write: bool) -> Any:
    """``p`` opened as a binary file, refused unless it is (or, for writing,
    becomes) a regular file; writing is :func:`_open_output`. The open never
    blocks: a FIFO is opened non-blocking and refused by its type before
    anything is read."""
    if write:
        return _open_output(p)
    return _regular_file(_open_fd(p, os.O_RDONLY | _NONBLOCK, write=False), p, write=False)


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
        return {"kind": kind, "json": key, "labels": self._labels(_labels_out(labels), name)}

    def _labels(self, labels: Any, name: str) -> Any:
        """The labels as JSON, or, when there are more than
        :data:`LABELS_INLINE` and all are strings or all integers, an array
        member (so that the header stays small however many agents)."""
        if labels is None or len(labels) <= LABELS_INLINE:
            return labels
        a = None
        if all(isinstance(v, str) for v in labels):
            a = np.array(labels, dtype=str)
        elif all(type(v) is int and -2**63 <= v < 2**63 for v in labels):
            a = np.array(labels, dtype=np.int64)
        if a is None or a.tolist() != labels:  # mixed, or strings numpy would cut (trailing NULs)
            return labels
        return {"array": self.member(name + ".labels", a)}


#: The suffix of result files, the only one ``save`` writes.
SUFFIX = ".npz"


def _save_path(path: PathLike) -> str:
    """Where ``save`` writes: ``path`` when it ends in ``.npz``, ``path``
    with ``.npz`` added when it has no suffix; any other suffix is refused
    (the file is an ``.npz`` archive whatever it is called, and ``load_result``
    reads the name given), and so is a folder (an existing one, or a path
    ending in a separator), rather than writing a file next to it."""
    p = _path_arg(path)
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


def save(result: Any, path: Union[PathLike, IO[bytes]], compress: bool = False) -> None:
    """Writes ``result`` (a SimulationResult, SweepResult or DomainResult) to
    ``path``: a name ending in ``.npz`` as given, a name with no suffix with
    ``.npz`` added (as :func:`load_result` then finds it), any other suffix
    a ``SatconsError`` naming the supported one, and so is a folder. The
    path is written through :func:`_open_output`: a regular file there is
    overwritten; a symlink, dangling or not, is refused (``save`` has no
    flag to replace one: remove it first), and so is a FIFO or device. A
    binary file object (one with ``write``, such as ``io.BytesIO`` or a file
    opened with ``"wb"``) is written from its current position and left
    open, as ``np.savez`` does."""
    if _is_file(path, "write"):
        name = _check_file(path, write=True)
        arrays = _arrays(result)
        try:
            (np.savez_compressed if compress else np.savez)(path, **arrays)
        except SatconsError:
            raise
        except (OSError, ValueError) as e:
            raise SatconsError(f"cannot write {name}: {getattr(e, 'strerror', None) or e}") from None
        return
    target = _save_path(path)
    arrays = _arrays(result)
    f = _open_regular(target, write=True)
    try:
        with f:  # a file object: numpy adds no suffix of its own
            (np.savez_compressed if compress else np.savez)(f, **arrays)
    except OSError as e:
        raise SatconsError(f"cannot write {target}: {e.strerror or e}") from None


def _arrays(result: Any) -> Dict[str, np.ndarray]:
    """The members of ``result``'s file: its arrays and the JSON header."""
    w = _Writer()
    value = w.value(result, "")
    header = {"format": FORMAT, "version": VERSION, "kind": type(result).__name__, "value": value}
    arrays = dict(w.arrays)
    arrays[HEADER] = _json_bytes(header)
    if arrays[HEADER].nbytes > JSON_MAX:
        raise SatconsError(f"cannot save: the result's description is {bytes_text(arrays[HEADER].nbytes)} of JSON, "
                           f"above the {bytes_text(JSON_MAX)} load_result reads (more than {LABELS_INLINE} agent "
                           "labels of mixed types are kept in it; use strings or integers)")
    return arrays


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
        self.charge(max(need, info.file_size), f"array {key!r}")

    def charge(self, nbytes: int, what: str) -> None:
        """Adds ``nbytes`` to what loading the file has needed so far and
        holds the total to the memory budget."""
        self.used += nbytes
        budget = _satcons.memory_budget()
        if self.used > budget:
            raise SatconsError(f"{self.path}: loading it needs more than {bytes_text(self.used)} (at {what}), "
                               f"above the memory budget of {bytes_text(budget)} (sc.set_memory_budget)")

    def json(self, key: str) -> Any:
        """The JSON member ``key``, parsed once its text is known to be at
        most :data:`JSON_MAX` bytes."""
        if key not in self.npz.files:
            raise self.bad(f"it names a missing member {key!r:.60}")
        a = self._bounded_text(key)
        self.charge(JSON_COST * a.nbytes, f"parsing {key!r}")
        try:
            return json.loads(a.tobytes().decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as e:
            raise self.bad(f"{key!r} is not JSON ({e})") from None

    def _bounded_text(self, key: str) -> np.ndarray:
        """The ``uint8`` array of member ``key``, read from at most
        ``JSON_MAX + NPY_HEAD_MAX + 1`` inflated bytes whatever the zip
        states (a stated size can lie; zip reads never pass it, but the
        bound does not rely on that)."""
        limit = JSON_MAX + NPY_HEAD_MAX
        too_big = self.bad(f"{key!r} holds more than {bytes_text(JSON_MAX)} of text, the cap for a JSON member "
                           "(a result's header is a few KB)")
        try:
            info = self.npz.zip.getinfo(key + ".npy")
            if info.file_size > limit:
                raise too_big
            with self.npz.zip.open(info) as f:
                data = f.read(limit + 1)
        except SatconsError:
            raise
        except Exception as e:  # noqa: BLE001 - a damaged member fails in zipfile in many ways
            raise self.bad(f"{key!r} cannot be read ({type(e).__name__}: {e})") from None
        if len(data) > limit:
            raise too_big
        try:
            a = np.lib.format.read_array(io.BytesIO(data), allow_pickle=False)
        except Exception as e:  # noqa: BLE001 - not an .npy array
            raise self.bad(f"{key!r} cannot be read ({type(e).__name__}: {e})") from None
        if a.dtype != np.uint8 or a.ndim != 1:
            raise self.bad(f"{key!r} is not UTF-8 text")
        if a.nbytes > JSON_MAX:
            raise too_big
        return a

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
        if isinstance(labels, dict):
            a = self.value(labels)
            if not isinstance(a, np.ndarray) or a.ndim != 1 or a.dtype.kind not in "Ui":
                raise self.bad("the labels are not a 1-D array of strings or integers")
            labels = a.tolist()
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


#: What a run's ``status`` may be (``StopReason::code`` in the core), and in
#: a sweep also ``cancelled`` for a run never started.
STATUSES = ("finished", "steady_state", "max_steps", "step_size_too_small", "non_finite", "invariant_violated",
            "memory_budget", "interrupted")
VERDICTS = ("consensus", "no consensus", "undecided")

_COUNTS = ("nfev", "nstep", "naccept", "nreject", "nbreakpoints", "nkinks", "nstiff", "nlinear", "nmatvec",
           "njev", "nlu", "ncorrected")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_real(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_fields(r: Any, bad: Any, spec: Dict[str, Any]) -> None:
    """Each named field of ``r`` passes its test (``spec[name] = (test, what)``)."""
    for k, (test, what) in spec.items():
        v = getattr(r, k)
        if not test(v):
            raise bad(f"{k} = {v!r:.40} is not {what}")


def _span_ok(v: Any) -> bool:
    return v is None or (isinstance(v, tuple) and len(v) == 2 and all(_is_real(x) and math.isfinite(x) for x in v)
                         and v[0] < v[1])


def _check_options(r: Any, bad: Any) -> None:
    """A run's options: every option the core has, each valid for the model."""
    opts = r.options
    if not isinstance(opts, dict):
        raise bad("options is not a dict")
    want = set(_satcons.default_options())
    missing, extra = sorted(want - set(opts)), sorted(set(opts) - want)
    if missing or extra:
        raise bad("options " + "; ".join(x for x in (
            f"lacks {', '.join(missing)}" if missing else "",
            f"has unknown {', '.join(map(repr, extra))}" if extra else "") if x))
    given = {k: v for k, v in opts.items() if v is not None}
    try:
        _satcons._check_options({k: (np.asarray(v) if isinstance(v, list) else v) for k, v in given.items()},
                                r.model.dim)
    except SatconsError as e:
        raise bad(f"its options are not valid ({e})") from None
    except Exception as e:  # noqa: BLE001 - a value of a type no option takes
        raise bad(f"its options are not valid ({type(e).__name__}: {e})") from None


def _check_simulation(r: Any, bad: Any) -> None:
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
        if not np.isfinite(r.x0).all():
            raise bad("x0 holds values that are not finite")
    _check_fields(r, bad, {
        **{k: (lambda v: _is_int(v) and v >= 0, "a count") for k in _COUNTS},
        "status": (lambda v: v in STATUSES, f"a status ({', '.join(STATUSES)})"),
        "message": (lambda v: isinstance(v, str), "a string"),
        "method": (lambda v: isinstance(v, str), "a string"),
        "success": (lambda v: v is (r.status in ("finished", "steady_state")),
                    f"what status {r.status!r} implies"),
        "settled": (lambda v: isinstance(v, bool), "True or False"),
        "linear_from": (lambda v: v is None or (_is_real(v) and math.isfinite(v)), "None or a finite time"),
        "t_span": (_span_ok, "None or a finite (start, end) with start < end"),
        "invariants": (lambda v: isinstance(v, dict) and all(_is_real(x) for x in v.values()),
                       "a dict of numbers"),
        "warnings": (lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v), "a list of strings"),
    })
    _check_trajectory(r, bad)
    if r.sol is not None:
        if not isinstance(r.sol, _satcons.DenseSolution):
            raise bad("sol is not a dense output")
        sol_dim = r.sol.__reduce__()[1][0]
        if sol_dim != dim:
            raise bad(f"the dense output has {sol_dim} components, the model {dim}")
    _check_options(r, bad)


def _check_sweep(r: Any, bad: Any) -> None:
    if not isinstance(r.x0, np.ndarray) or r.x0.ndim != 2:
        raise bad("x0 is not a 2-D array")
    m, dim = r.x0.shape
    _shape(bad, "x_final", r.x_final, (m, dim))
    for f in dataclasses.fields(r):
        a = getattr(r, f.name)
        if f.name in ("x0", "x_final", "interrupted"):
            continue
        kind = "O" if f.name in ("status", "verdict") else "b" if f.name == "consensus" else "biuf"
        _shape(bad, f.name, a, (m,), kind)
    if not isinstance(r.interrupted, bool):
        raise bad(f"interrupted = {r.interrupted!r:.40} is not True or False")
    for name, allowed in (("verdict", VERDICTS), ("status", STATUSES + ("cancelled",))):
        col = getattr(r, name)
        odd = [k for k, v in enumerate(col) if v not in allowed]
        if odd:
            raise bad(f"{name}[{odd[0]}] = {col[odd[0]]!r:.40} is not one of {', '.join(allowed)}")
    if not np.array_equal(r.consensus, r.verdict == "consensus"):
        k = int(np.argmax(r.consensus != (r.verdict == "consensus")))
        raise bad(f"consensus[{k}] = {bool(r.consensus[k])} contradicts verdict[{k}] = {r.verdict[k]!r}")
    if r.predicted.dtype.kind not in "iu" or not np.isin(r.predicted, (-1, 0, 1)).all():
        raise bad("predicted holds values other than -1, 0 and 1")
    _check_sweep_values(r, bad)


def _check_sweep_values(r: Any, bad: Any) -> None:
    """A sweep's numbers are what runs write: initial states finite, counts
    non-negative integers, end times finite for every run that started,
    times to consensus finite or NaN (never reached)."""
    if not np.isfinite(r.x0).all():
        raise bad("x0 holds values that are not finite")
    for name in ("nfev", "naccept", "nreject"):
        col = getattr(r, name)
        if col.dtype.kind not in "iu" or (col < 0).any():
            raise bad(f"{name} holds values that are not non-negative integers")
    started = r.status != "cancelled"
    if not np.isfinite(r.t_final[started]).all():
        k = int(np.flatnonzero(started & ~np.isfinite(r.t_final))[0])
        raise bad(f"t_final[{k}] = {r.t_final[k]!r} is not finite, although run {k} started")
    if np.isinf(r.time_to_consensus).any():
        raise bad("time_to_consensus holds infinite values (a time, or NaN for never)")


def _check_domain(r: Any, bad: Any) -> None:
    from ._api import THEOREMS
    from ._sweep import DECISION_NAMES

    if type(r.sweep).__name__ != "SweepResult":
        raise bad("the domain result has no sweep")
    if not isinstance(r.model, (_satcons.SingleIntegrator, _satcons.DoubleIntegrator)):
        raise bad("the result has no model")
    d = r.model.agent_dim
    _shape(bad, "decision_value", r.decision_value, (len(r.sweep),) if d == 1 else (len(r.sweep), d))
    if r.sweep.x0.shape[1] != r.model.dim:
        raise bad(f"the sweep's states have {r.sweep.x0.shape[1]} components, the model {r.model.dim}")
    _check_fields(r, bad, {
        "decision_name": (lambda v: v in DECISION_NAMES, f"one of {', '.join(map(repr, DECISION_NAMES))}"),
        "bounds": (lambda v: isinstance(v, tuple) and len(v) == 2 and all(_is_real(x) and math.isfinite(x) for x in v),
                   "a (low, high) pair of finite numbers"),
        "theorem": (lambda v: v is None or v in THEOREMS, f"None or one of {', '.join(THEOREMS)}"),
        "seed": (lambda v: v is None or (_is_int(v) and 0 <= v < 2**63), "None or a non-negative integer"),
    })
    _check_domain_agrees(r, bad)


def _check_domain_agrees(r: Any, bad: Any) -> None:
    """The fields of a DomainResult that follow from its model and sweep
    are the ones they give: the bounds, no theorem for the radial map, and
    (scalar agents) the decision values of the sweep, or their plain means
    where the sweep has none."""
    from ._sweep import region_bounds

    want = region_bounds(r.model)
    if r.bounds != want:
        raise bad(f"bounds = {r.bounds} are not the model's {want} (the largest lower and smallest upper "
                  "saturation bound)")
    if r.theorem is not None and isinstance(r.model.saturation, _satcons.RadialSaturation):
        raise bad(f"theorem = {r.theorem!r} is not None, although no theorem covers the radial saturation")
    if r.model.agent_dim != 1:
        return
    sv = np.asarray(r.sweep.decision_value, dtype=float)
    plain = "not conserved" in r.decision_name
    if plain and not np.isnan(sv).all():
        raise bad(f"decision_name = {r.decision_name!r} says nothing is conserved, but the sweep has decision values")
    if not plain and not np.array_equal(r.decision_value, sv, equal_nan=True):
        k = int(np.argmax(~((r.decision_value == sv) | (np.isnan(r.decision_value) & np.isnan(sv)))))
        raise bad(f"decision_value[{k}] = {r.decision_value[k]!r} is not the sweep's {sv[k]!r}")


def _check(r: Any, bad: Any) -> None:
    """The loaded fields fit together: every field has the type the class
    gives it, every array the shape and kind the others imply, and values
    that depend on each other agree."""
    {"SimulationResult": _check_simulation, "SweepResult": _check_sweep,
     "DomainResult": _check_domain}[type(r).__name__](r, bad)


def load_result(path: Union[PathLike, IO[bytes]]) -> Union[SimulationResult, SweepResult, DomainResult]:
    """Reads the result that ``save`` wrote to ``path``: a :class:`SimulationResult`,
    :class:`SweepResult` or :class:`DomainResult`, as it was saved (arrays
    bit for bit, the model rebuilt through the core's checks, the dense
    output callable again).

    ``path`` is read as given whatever its name; where there is no such
    file, ``path`` with ``.npz`` added is read if it exists (the name
    :meth:`SimulationResult.save` writes for a path with no suffix, and
    earlier versions wrote for any path not ending in ``.npz``).

    ``path`` may also be a binary file object (one with ``read`` and
    ``seek``, such as ``io.BytesIO`` or a file opened with ``"rb"``), as
    ``np.load`` takes: the result is read from its current position and
    the file is left open. A stream that cannot seek is refused (the
    archive's directory is at its end).

    The result's class is the one that was saved; type checkers see the
    union of the three, narrowed by ``isinstance(back, sc.SimulationResult)``
    and the like.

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
    if _is_file(path, "read"):
        name = _check_file(path, write=False)
        try:
            return _load_open(path, name)
        except SatconsError:
            raise
        except (OSError, ValueError) as e:  # the file object failed to read or seek
            raise SatconsError(f"cannot read {name}: {getattr(e, 'strerror', None) or e}") from None
    p = _path_arg(path)
    if not os.path.exists(p) and not p.endswith(SUFFIX) and os.path.isfile(p + SUFFIX):
        p += SUFFIX
    f = _open_regular(p, write=False)
    with f:
        return _load_open(f, p)


def _load_open(f: Any, p: str) -> Any:
    """The result in the open binary file ``f`` (named ``p``), read from
    where it stands."""
    start = f.tell()
    magic = f.read(4)
    f.seek(start)
    if magic.startswith(b"\x93NUM"):
        # Refused unread: np.load would read the whole array.
        raise SatconsError(f"{p} is a single numpy array, not a satcons result file (an .npz written by res.save)")
    if not magic.startswith(b"PK"):
        raise SatconsError(f"{p} is not a satcons result file (an .npz written by res.save)")
    try:
        npz = np.load(f, allow_pickle=False)
    except OSError as e:
        raise SatconsError(f"cannot read {p}: {e.strerror or e}") from None
    except Exception as e:  # noqa: BLE001 - whatever numpy or zipfile make of a foreign file
        raise SatconsError(f"{p} is not a satcons result file (an .npz written by res.save): {e}") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise SatconsError(f"{p} is a single numpy array, not a satcons result file (an .npz written by res.save)")
    with npz:
        if len(npz.files) > MAX_MEMBERS:
            raise SatconsError(f"{p} is not a satcons result file: it has {len(npz.files)} members "
                               f"(a result has a few dozen)")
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
    kind = head.get("kind")
    value = head.get("value")
    named = value.get("result") if isinstance(value, dict) else None
    if kind != named:
        raise r.bad(f"its kind {kind!r:.40} is not the class of the result it holds ({named!r:.40})")
    return r.result(value)
