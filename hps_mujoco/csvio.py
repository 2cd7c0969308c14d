"""Reading numeric CSV tables with a header row (road profiles, design batches).

Errors are :class:`~hps_mujoco.params.ParameterError` naming the file, and the row and column
where it applies. Blank rows are skipped. NaN cells are returned as NaN: what is allowed depends
on the column, so callers check values.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Sequence

import numpy as np

from .params import ParameterError


def read_columns(path: str | Path, columns: Sequence[str], what: str) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Read the named numeric ``columns`` (others ignored) of a CSV file.

    ``what`` names the file in messages (e.g. "road file"). Returns (column -> float array (k,),
    the file's row number of each value (k,), counting the header as row 1).
    """
    p = Path(path)
    label = f"{what} {str(p)!r}"
    if not p.is_file():
        raise ParameterError(f"{label} does not exist")
    with p.open(newline="") as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise ParameterError(f"{label} is empty") from None
        missing = [c for c in columns if c not in header]
        if missing:
            raise ParameterError(f"{label} lacks column(s) {', '.join(missing)} (header must contain "
                                 f"{','.join(columns)})")
        idx = [header.index(c) for c in columns]
        values: list[list[float]] = []
        rows: list[int] = []
        for row_no, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            cells = []
            for name, i in zip(columns, idx):
                try:
                    cells.append(float(row[i]))
                except (ValueError, IndexError):
                    cell = row[i] if i < len(row) else ""
                    raise ParameterError(f"{label} row {row_no}: non-numeric or missing cell in {name}: "
                                         f"{cell!r}") from None
            values.append(cells)
            rows.append(row_no)
    arr = np.array(values, dtype=float).reshape(-1, len(columns))
    return {name: arr[:, j] for j, name in enumerate(columns)}, np.array(rows, dtype=int)


def header_of(path: str | Path) -> list[str]:
    """Header cells of a CSV file ([] if it is missing or empty)."""
    p = Path(path)
    if not p.is_file():
        return []
    with p.open(newline="") as fh:
        try:
            return [h.strip() for h in next(csv.reader(fh))]
        except StopIteration:
            return []
