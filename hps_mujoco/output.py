"""Result writers: JSON, traces (.npz / .csv). Every file is written atomically (to a temporary
file in the same folder, then renamed), so an interrupted or failed run never leaves a partial
result file behind. NaN never reaches a file as a number: it is written as null (JSON) or empty (CSV).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import numpy as np

from .params import ParameterError


def check_writable(path: str | Path, suffixes: tuple[str, ...] | None = None, what: str = "output") -> Path:
    """Validate an output path before any work is done: its folder exists and the suffix is allowed."""
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise ParameterError(f"{what} path {str(p)!r} must end in one of {', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"{what} folder {str(parent)!r} does not exist")
    if p.is_dir():
        raise ParameterError(f"{what} path {str(p)!r} is a folder")
    return p


def _umask_mode() -> int:
    """0o666 minus the process umask: the mode an ordinary open() would give a new file."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def publish(tmp: str | Path, path: str | Path) -> None:
    """Give a finished temporary file ordinary permissions and rename it over ``path``."""
    os.chmod(tmp, _umask_mode())   # mkstemp creates 0600 files
    os.replace(tmp, path)


@contextmanager
def staged(path: str | Path) -> Iterator[str]:
    """Yield a temporary file name beside ``path``; when the block succeeds the file replaces
    ``path`` (with ordinary permissions), when it raises the temporary file is removed and
    ``path`` is left as it was."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=str(p.parent if str(p.parent) else "."))
    os.close(fd)
    try:
        yield tmp
        publish(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write(path: str | Path, write: Callable[[io.IOBase], None], binary: bool = False) -> Path:
    """Call ``write(fh)`` on a temporary file beside ``path`` and rename it over ``path`` on success."""
    with staged(path) as tmp:
        with open(tmp, "wb" if binary else "w", **({} if binary else {"newline": ""})) as fh:
            write(fh)
    return Path(path)


def json_safe(obj: Any) -> Any:
    """Convert NumPy scalars/arrays and non-finite floats (-> None) into JSON-ready values."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def dumps(obj: Any) -> str:
    """JSON text with NaN/inf as null (never the non-standard NaN token)."""
    return json.dumps(json_safe(obj), indent=2, allow_nan=False)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as JSON atomically."""
    text = dumps(obj) + "\n"
    return atomic_write(path, lambda fh: fh.write(text))


def write_columns(path: str | Path, columns: dict[str, np.ndarray]) -> Path:
    """Write equal-length 1-D columns to ``.csv`` (header row) or ``.npz``, atomically."""
    p = Path(path)
    lengths = {np.asarray(v).shape[0] for v in columns.values()}
    if len(lengths) != 1:
        raise ValueError("all columns must have the same length")
    if p.suffix.lower() == ".npz":
        def w(fh: Any) -> None:
            np.savez_compressed(fh, **{k: np.asarray(v) for k, v in columns.items()})
        return atomic_write(p, w, binary=True)

    def wcsv(fh: Any) -> None:
        writer = csv.writer(fh)
        names = list(columns)
        writer.writerow(names)
        arrays = [np.asarray(columns[k]) for k in names]
        for row in zip(*arrays):
            writer.writerow([_cell(v) for v in row])
    return atomic_write(p, wcsv)


def _cell(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (np.integer, int)):
        return str(int(v))
    f = float(v)
    return repr(f) if math.isfinite(f) else ""
