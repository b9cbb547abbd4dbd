"""Deterministic JSON encoding and atomic file writes.

All JSON written by dmgplan goes through :func:`dumps`: sorted keys, floats rounded to a fixed
number of significant digits, NaN/inf rejected, so that the same input gives byte-identical
output. Files are written with :func:`atomic_write`: a regular file through a temporary file in the
same folder and ``os.replace``, so a reader never sees half a file and an interrupted write leaves
nothing; a symbolic link is followed to its target; a terminal, a pipe or ``-`` is written through.

Timings (keys named ``time_s`` or ending in ``_time_s``) are the only fields that differ between
two runs on the same input; with the environment variable ``DMGPLAN_DETERMINISTIC=1`` :func:`dumps`
writes them as 0.0, so that whole outputs can be compared byte for byte (docs/reliability.md).
"""

from __future__ import annotations

import json
import json.encoder
import math
import os
import stat
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.errors import InputError

_encode_str = json.encoder.encode_basestring_ascii

FLOAT_DIGITS = 12
"""Significant digits kept for floats in JSON output."""

DETERMINISTIC_ENV = "DMGPLAN_DETERMINISTIC"
"""Environment variable: when ``1``, :func:`dumps` writes every timing (``time_s``, ``*_time_s``) as 0.0."""


def _is_timing(key: str, value: Any) -> bool:
    """A timing field: a number under a key ``time_s`` or ``*_time_s``."""
    is_number = isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_))
    return is_number and (key == "time_s" or key.endswith("_time_s"))


def _clean(obj: Any, zero_times: bool = False) -> Any:
    """Convert numpy types to plain Python and round floats to :data:`FLOAT_DIGITS`.

    ``zero_times``: write timings (:func:`_is_timing`) as 0.0. Plain dicts, lists and floats (the
    bulk of a plan) are dispatched on their exact type first (:func:`_clean_dict`,
    :func:`_clean_list`); anything else goes through :func:`_clean_other`.
    """
    t = type(obj)
    if t is float:
        return _round(obj)
    if t is dict:
        return _clean_dict(obj, zero_times)
    if t is list or t is tuple:
        return _clean_list(obj, zero_times)
    if t is str or t is int or t is bool or obj is None:
        return obj
    return _clean_other(obj, zero_times)


def _clean_dict(obj: dict, zero_times: bool) -> dict:
    """:func:`_clean` of a plain dict: keys as strings, values cleaned (timings zeroed if asked).

    The common value types are handled inline (a plan has some 1,500 values); a timing is a
    number under a key ending in ``time_s`` (:func:`_is_timing` decides).
    """
    out = {}
    get = _ROUNDED.get
    for k, v in obj.items():
        if type(k) is not str:
            k = str(k)
        t = type(v)
        if t is float:
            out[k] = 0.0 if zero_times and k.endswith("time_s") and _is_timing(k, v) else (
                r if (r := get(v)) is not None else _round(v))
        elif t is str or v is None or t is bool:
            out[k] = v
        elif t is int:  # a timing (as _is_timing decides for an int) or the int itself
            out[k] = 0.0 if zero_times and (k == "time_s" or k.endswith("_time_s")) else v
        elif t is list or t is tuple:
            out[k] = _clean_list(v, zero_times)
        elif t is dict:
            out[k] = _clean_dict(v, zero_times)
        elif zero_times and _is_timing(k, v):
            out[k] = 0.0
        else:
            out[k] = _clean(v, zero_times)
    return out


def _clean_list(obj, zero_times: bool) -> list:
    """:func:`_clean` of a plain list or tuple (floats rounded through the memo of :func:`_round`,
    looked up inline; a miss calls :func:`_round`). Nested plain lists
    (points, force pairs) and dicts (trajectory samples) go straight to their cleaners."""
    get = _ROUNDED.get
    return [(r if (r := get(v)) is not None else _round(v)) if type(v) is float else
            _clean_list(v, zero_times) if type(v) is list else
            _clean_dict(v, zero_times) if type(v) is dict else _clean(v, zero_times) for v in obj]


def _clean_other(obj: Any, zero_times: bool) -> Any:
    """:func:`_clean` for subclasses of dict/list/float and numpy types."""
    if isinstance(obj, dict):
        return {str(k): 0.0 if zero_times and _is_timing(str(k), v) else _clean(v, zero_times) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v, zero_times) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist(), zero_times)
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _round(float(obj))
    if isinstance(obj, Mapping):  # a typed result that reads as its document (dmgplan.planning.result)
        return _clean(dict(obj), zero_times)
    return obj


_ROUNDED: dict[float, float] = {}
"""Memo of :func:`_round` (plans repeat the same coordinates many times); cleared when large."""


def _round(x: float) -> float:
    """``x`` rounded to :data:`FLOAT_DIGITS` significant digits (-0.0 becomes 0.0); NaN/inf refused."""
    r = _ROUNDED.get(x)
    if r is not None:
        return r
    if not math.isfinite(x):
        raise ValueError(f"non-finite float {x!r} cannot be written to JSON")
    r = 0.0 if x == 0.0 else float(f"{x:.{FLOAT_DIGITS}g}")
    if len(_ROUNDED) > 200_000:
        _ROUNDED.clear()
    _ROUNDED[x] = r
    return r


_TEXT: dict[float, str] = {}
"""Memo of a float's JSON text once rounded (``repr(_round(x))``); cleared when large."""

_KEYS: dict[str, str] = {}
"""Memo of an object key's JSON text with its colon (``"key":``)."""


def float_text(x: float) -> str:
    """JSON text of the float ``x`` as every writer here prints it: ``repr`` of ``x`` rounded to
    :data:`FLOAT_DIGITS` significant digits (``-0.0`` as ``0.0``); NaN/inf raise ValueError.

    The one float formatter of dmgplan's JSON (memoised): :func:`dumps`, :func:`dumps_compact`
    and the writers that assemble documents from arrays (:func:`float_texts`) print the same text.
    """
    t = _TEXT.get(x)
    return _new_float_text(x) if t is None else t


def _new_float_text(x: float) -> str:
    """:func:`float_text` of a value not in the memo (formatted and kept)."""
    t = _format(x)
    if len(_TEXT) > 200_000:
        _TEXT.clear()
    _TEXT[x] = t
    return t


def _format(x: float) -> str:
    """``repr(_round(x))`` without the round trip through a float where the digits tell it.

    ``s = f"{x:.12g}"`` has at most 12 significant digits, so the double nearest to it prints with
    the same digits (any decimal of 15 digits or fewer is the shortest one of its double): ``repr``
    writes ``s`` itself when it has a decimal point and no exponent, and ``s + ".0"`` for a whole
    number below 10^12 (``.12g`` writes those without an exponent, as ``repr`` does below 10^16).
    Exponents (``.12g`` and ``repr`` switch to them at other magnitudes) go through the float.
    """
    if x == 0.0:
        return "0.0"
    if not math.isfinite(x):
        raise ValueError(f"non-finite float {x!r} cannot be written to JSON")
    s = f"{x:.{FLOAT_DIGITS}g}"
    if "e" in s:
        return repr(float(s))
    return s if "." in s else s + ".0"


_float_text = float_text


def float_texts(a) -> list[str]:
    """:func:`float_text` of every value of the array ``a`` (any shape, flattened in C order).

    Each distinct value is formatted once (``np.unique``), so a large array of repeated
    coordinates costs about one formatting per distinct value. NaN/inf raise ValueError.
    """
    a = np.asarray(a, dtype=float).ravel()
    if not a.size:
        return []
    values, inverse = np.unique(a, return_inverse=True)
    text = np.array([float_text(x) for x in values.tolist()], dtype=object)
    return text[inverse.ravel()].tolist()


def string_text(s: str) -> str:
    """JSON text of the string ``s`` (ASCII, escaped), as :func:`json.dumps` writes it."""
    return _encode_str(s)


def _key_text(k: str) -> str:
    t = _KEYS.get(k)
    if t is None:
        t = _KEYS[k] = _encode_str(k) + ":"
    return t


def _text(obj: Any, zt: bool) -> str:
    """``json.dumps(_clean(obj, zt), sort_keys=True, separators=(",", ":"), allow_nan=False)`` in one pass.

    The plain types are written here (floats through :func:`_round` and a memo of their text,
    keys sorted, strings escaped by :mod:`json`'s own ASCII escaper); anything else is cleaned by
    :func:`_clean` and written by :func:`json.dumps`, so that every byte is theirs.
    """
    t = type(obj)
    if t is float:
        return _float_text(obj)
    if t is dict:
        return _dict_text(obj, zt)
    if t is list or t is tuple:
        return _list_text(obj, zt)
    if t is str:
        return _encode_str(obj)
    if t is int:
        return int.__repr__(obj)
    if obj is None:
        return "null"
    if t is bool:
        return "true" if obj else "false"
    if isinstance(obj, Mapping) and not isinstance(obj, dict):  # a typed result (as _clean_other: its dict)
        return _dict_text(dict(obj), zt)
    if isinstance(obj, np.ndarray):
        return _text(obj.tolist(), zt)
    return _PLAIN(_clean(obj, zt))


def _dict_text(obj: dict, zt: bool) -> str:
    """:func:`_text` of a plain dict (the timing rule of :func:`_clean_dict`).

    Keys that are not all plain strings (found while sorting or writing) send the whole dict through
    :func:`_clean_dict` and :func:`json.dumps`, as :func:`_clean` does. The sorted keys of a key set
    (in its insertion order), their texts and timing flags are kept (:func:`_key_order`): a plan
    writes many records with the same keys (samples, limit violations).
    """
    order = _ORDERS.get(tuple(obj))
    if order is None:
        order = _key_order(obj)
        if order is None:
            return _PLAIN(_clean_dict(obj, zt))
    parts = []
    append = parts.append
    float_get = _TEXT.get
    for k, kt, timing in order:
        v = obj[k]
        t = type(v)
        if t is float:
            r = "0.0" if zt and timing and _is_timing(k, v) else (float_get(v) or _new_float_text(v))
        elif t is list:
            r = _list_text(v, zt)
        elif t is str:
            r = _encode_str(v)
        elif t is int:
            r = "0.0" if zt and (k == "time_s" or k.endswith("_time_s")) else int.__repr__(v)
        elif t is dict:
            r = _dict_text(v, zt)
        elif t is tuple:
            r = _list_text(v, zt)
        elif v is None:
            r = "null"
        elif t is bool:
            r = "true" if v else "false"
        elif zt and _is_timing(k, v):
            r = "0.0"
        else:
            r = _text(v, zt)
        append(kt + r)
    return "{" + ",".join(parts) + "}"


_ORDERS: dict[tuple, tuple] = {}
"""Memo of :func:`_key_order` by a dict's keys in insertion order; cleared when large."""


def _key_order(obj: dict) -> tuple | None:
    """``(key, '"key":', ends with 'time_s')`` of a dict's keys, sorted; None when a key is not a
    plain string (or the keys cannot be sorted). Kept in :data:`_ORDERS`."""
    try:
        keys = sorted(obj)
    except TypeError:
        return None
    if any(type(k) is not str for k in keys):
        return None
    order = tuple((k, _KEYS.get(k) or _key_text(k), k.endswith("time_s")) for k in keys)
    if len(_ORDERS) > 20_000:
        _ORDERS.clear()
    _ORDERS[tuple(obj)] = order
    return order


def _list_text(obj, zt: bool) -> str:
    """:func:`_text` of a plain list or tuple."""
    get = _TEXT.get
    return "[" + ",".join([(get(v) or _new_float_text(v)) if type(v) is float else
                           _list_text(v, zt) if type(v) is list else
                           _dict_text(v, zt) if type(v) is dict else _text(v, zt) for v in obj]) + "]"


def _PLAIN(cleaned: Any) -> str:
    return json.dumps(cleaned, sort_keys=True, separators=(",", ":"), allow_nan=False)


def dumps(obj: Any, indent: int | None = None, deterministic: bool | None = None) -> str:
    """Encode ``obj`` as deterministic JSON (sorted keys, fixed float precision).

    Parameters
    ----------
    obj : Any
        Dicts, lists, numbers (numpy included), strings, booleans, None.
    indent : int or None
        Indentation; None gives one compact line (for JSON lines).
    deterministic : bool, optional
        Write timings (``time_s``, ``*_time_s``) as 0.0. Default: from the environment variable
        ``DMGPLAN_DETERMINISTIC=1`` (:func:`deterministic_env`).
    """
    zero_times = deterministic_env() if deterministic is None else bool(deterministic)
    if indent is None:  # one line: written in one pass (_text), byte for byte json.dumps of _clean
        return _text(obj, zero_times)
    sep = (",", ": ")
    return json.dumps(_clean(obj, zero_times), sort_keys=True, indent=indent, separators=sep, allow_nan=False)


def dumps_compact(obj: Any, deterministic: bool | None = None, width: int = 160) -> str:
    """:func:`dumps` laid out for people: objects indented, each array of numbers on one line, and
    each small record (a sample, a point) on one line when it fits in ``width`` characters.

    The same values and key order as :func:`dumps`; only the whitespace differs.
    """
    zero_times = deterministic_env() if deterministic is None else bool(deterministic)
    return _layout(_clean(obj, zero_times), 0, width)


def _one_line(v: Any) -> str:
    return json.dumps(v, sort_keys=True, separators=(", ", ": "), allow_nan=False)


def _flat(v: Any) -> bool:
    """A scalar, an array of scalars, or an array / object of those (one level deeper at most)."""
    scalar = (str, int, float, bool, type(None))
    if isinstance(v, scalar):
        return True
    items = v.values() if isinstance(v, dict) else v
    return all(isinstance(x, scalar) or (isinstance(x, list) and all(isinstance(y, scalar) for y in x)) for x in items)


def _layout(v: Any, level: int, width: int) -> str:
    pad, inner = " " * level, " " * (level + 1)
    if isinstance(v, list) and all(isinstance(x, (str, int, float, bool, type(None))) for x in v):
        return _one_line(v)
    if (isinstance(v, (dict, list)) and _flat(v)) and len(line := _one_line(v)) + level <= width:
        return line
    if isinstance(v, dict):
        if not v:
            return "{}"
        body = ",\n".join(f"{inner}{json.dumps(k)}: {_layout(v[k], level + 1, width)}" for k in sorted(v))
        return "{\n" + body + "\n" + pad + "}"
    if isinstance(v, list):
        body = ",\n".join(inner + _layout(x, level + 1, width) for x in v)
        return "[\n" + body + "\n" + pad + "]"
    return _one_line(v)


def deterministic_env() -> bool:
    """True when ``DMGPLAN_DETERMINISTIC`` is set (and not ``0``): timings are written as 0.0."""
    return os.environ.get(DETERMINISTIC_ENV, "") not in ("", "0")


def atomic_write(path: str | os.PathLike, text: str | bytes) -> Path:
    """Write ``text`` to ``path``: atomically when it is a regular file, through when it is not.

    - a regular file (or a new name): a temporary file in the same folder, then ``os.replace``, so
      a reader never sees half a file and an interrupted write leaves the old one; an existing
      file keeps its permission bits;
    - a symbolic link: followed (the whole chain) and its target written as above; the link stays;
    - a character device, a FIFO or a socket (a terminal, a pipe): written through, never replaced;
    - ``-``: written through to the standard output.

    Returns the path written (the link's target for a link). Raises :class:`InputError` if the
    path is a folder or its folder does not exist or is not writable.
    """
    data = text.encode() if isinstance(text, str) else text
    if str(path) == "-":
        _write_stdout(data)
        return Path("-")
    path = Path(path)
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    try:
        st = os.stat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}; choose another path", param="out") from exc
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(f"cannot write {path}: it is a folder; give a file name (e.g. {path / 'out.json'})",
                         param="out")
    if st is not None and not stat.S_ISREG(st.st_mode):
        return _write_through(path, data)
    return _replace(path, data, None if st is None else stat.S_IMODE(st.st_mode))


def _write_stdout(data: bytes) -> None:
    """``data`` on the standard output (its byte stream when it has one)."""
    out = getattr(sys.stdout, "buffer", None)
    if out is None:
        sys.stdout.write(data.decode())
    else:
        sys.stdout.flush()
        out.write(data)
    sys.stdout.flush()


def _write_through(path: Path, data: bytes) -> Path:
    """Write ``data`` into the existing non-regular file ``path`` (a device, a FIFO) as it is."""
    try:
        fd = os.open(path, os.O_WRONLY | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}; choose another path", param="out") from exc
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    finally:
        os.close(fd)
    return path


def _replace(path: Path, data: bytes, mode: int | None) -> Path:
    """Write ``data`` to the regular file ``path`` atomically (temp file + rename); ``mode``: its bits."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: folder {folder} does not exist; create it or choose another path", param="out")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}; choose another path", param="out") from exc
    try:
        if mode is None:  # mkstemp creates the file 0600; give it the permissions of a normally created file
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def write_json(path: str | os.PathLike, obj: Any, indent: int | None = 1) -> Path:
    """Write ``obj`` as deterministic JSON to ``path`` atomically (with a trailing newline)."""
    return atomic_write(path, dumps(obj, indent=indent) + "\n")


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file; a missing file or invalid JSON raises :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"file not found: {path}")
    try:
        return json.loads(path.read_text(encoding="utf-8-sig"))  # -sig: tolerate an editor's byte-order mark
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path} is not valid JSON ({exc}); was it written by dmgplan?") from exc
