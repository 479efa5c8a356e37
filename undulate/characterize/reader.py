"""Bench-data CSV files as validated columns (docs/model.md §4, §5).

:func:`read_bench_csv` turns any file into the columns one kind of bench test needs, or raises
one :class:`~undulate.errors.DataError` naming the file and, where it applies, the line and
column. It is the only reader: the three kinds differ only in :data:`COLUMN_SETS`,
:data:`TEXT_COLUMNS` and :data:`FORMATS`.
"""

from __future__ import annotations

import csv
import hashlib
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from undulate.config.loader import decode_text, finite_number, read_bytes
from undulate.errors import DataError

Kind = Literal["stiffness", "damping", "friction"]

MAX_FILE_BYTES = 50_000_000
MAX_ABS_VALUE = 1e12  # anything larger is a unit or format mistake, and would overflow the fits

# Required numeric columns of each kind; the first alternative fully present is used.
COLUMN_SETS: dict[str, tuple[tuple[str, ...], ...]] = {
    "stiffness": (("force_N", "deflection_m"),),
    "damping": (("time_s", "displacement_m"), ("time_s", "angle_rad")),
    "friction": (("speed_m_s", "force_N", "weight_N"), ("speed_m_s", "mu")),
}
TEXT_COLUMNS: dict[str, tuple[str, ...]] = {
    "stiffness": ("specimen",),
    "damping": (),
    "friction": (),
}
FORMATS = {
    "stiffness": "force_N,deflection_m[,specimen]",
    "damping": "time_s plus displacement_m or angle_rad",
    "friction": "speed_m_s,force_N,weight_N or speed_m_s,mu",
}


@dataclass(frozen=True)
class BenchData:
    """The used columns of one bench-data file.

    ``columns`` maps a column name to a float64 array (text columns such as ``specimen`` to an
    array of ``str``); ``line_numbers`` gives the file line of each row, for error messages.
    """

    path: Path
    sha256: str
    kind: str
    columns: dict[str, np.ndarray]
    line_numbers: np.ndarray

    def lines(self, mask: np.ndarray, limit: int = 5) -> str:
        """File line numbers where ``mask`` holds, e.g. ``"4, 9, 12"``."""
        lines = self.line_numbers[np.asarray(mask, dtype=bool)]
        shown = ", ".join(str(int(n)) for n in lines[:limit])
        return shown + (f" (and {lines.size - limit} more)" if lines.size > limit else "")


def file_sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def read_bench_csv(path: str | Path, kind: Kind) -> BenchData:
    """Read a bench-data CSV (docs/model.md §4): header row, SI units, one row per sample.

    Blank lines and lines starting with ``#`` are skipped; columns other than the ones the kind
    needs are ignored. Every problem (missing file, binary or non-UTF-8 content, missing
    columns, ragged rows, non-numeric, NaN or infinite cells, no rows) raises one
    :class:`DataError` naming the file and, where it applies, the line and column.
    """
    if kind not in COLUMN_SETS:
        raise DataError(f"unknown bench-data kind {kind!r}; allowed: {', '.join(COLUMN_SETS)}")
    path = Path(path)
    raw = _read_bytes(path)
    text = decode_text(raw, path, DataError, "a CSV text file")
    rows = _csv_rows(path, text)
    if not rows:
        raise DataError(f"{path}: the file is empty (expected a header row: {FORMATS[kind]})")
    header_line, header = rows[0]
    names = [h.strip().lstrip("\ufeff") for h in header]
    columns_used = _choose_columns(path, kind, names)
    data_rows = rows[1:]
    if not data_rows:
        raise DataError(f"{path}: no data rows after the header (line {header_line})")
    index = {name: i for i, name in enumerate(names)}
    out: dict[str, list[Any]] = {c: [] for c in columns_used}
    text_cols = [c for c in TEXT_COLUMNS[kind] if c in index]
    out.update({c: [] for c in text_cols})
    line_numbers = []
    for line, cells in data_rows:
        if len(cells) != len(names):
            raise DataError(
                f"{path}, line {line}: {len(cells)} cells, but the header has {len(names)} columns"
            )
        for col in columns_used:
            out[col].append(_number(path, line, col, cells[index[col]]))
        for col in text_cols:
            label = cells[index[col]].strip()
            if not label:
                raise DataError(f"{path}, line {line}, column {col}: empty cell")
            out[col].append(label)
        line_numbers.append(line)
    arrays = {c: np.asarray(out[c], dtype=np.float64) for c in columns_used}
    arrays.update({c: np.asarray(out[c], dtype=str) for c in text_cols})
    return BenchData(path, file_sha256(raw), kind, arrays, np.asarray(line_numbers, dtype=np.int64))


def _read_bytes(path: Path) -> bytes:
    try:
        if not path.is_file():
            what = "is a directory, not a file" if path.is_dir() else "not found"
            raise DataError(f"data file {path}: {what}")
        if path.stat().st_size > MAX_FILE_BYTES:
            raise DataError(
                f"{path}: larger than {MAX_FILE_BYTES // 1_000_000} MB; not a bench-data file"
            )
        return read_bytes(path, "data file", max_bytes=MAX_FILE_BYTES, error=DataError)
    except OSError as exc:
        raise DataError(f"cannot read data file {path}: {exc.strerror or exc}") from None


def _csv_rows(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """Non-blank, non-comment rows with their 1-based line numbers."""
    rows = []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for cells in reader:
            line = reader.line_num
            if not cells or all(not c.strip() for c in cells) or cells[0].lstrip().startswith("#"):
                continue
            rows.append((line, cells))
    except csv.Error as exc:
        raise DataError(f"{path}, line {reader.line_num}: malformed CSV ({exc})") from None
    return rows


def _choose_columns(path: Path, kind: str, names: list[str]) -> tuple[str, ...]:
    present = set(names)
    duplicates = sorted({n for n in names if names.count(n) > 1 and n})
    if duplicates:
        raise DataError(f"{path}: duplicate column(s) {', '.join(duplicates)}")
    complete = [alt for alt in COLUMN_SETS[kind] if set(alt) <= present]
    if len(complete) > 1:
        raise DataError(
            f"{path}: ambiguous columns: the file has both {','.join(complete[0])} and "
            f"{','.join(complete[1])}; keep one set"
        )
    if complete:
        return complete[0]
    closest = max(COLUMN_SETS[kind], key=lambda alt: len(set(alt) & present))
    missing = [c for c in closest if c not in present]
    found = ", ".join(n for n in names if n) or "(none)"
    hint = ""
    if len(names) == 1 and any(sep in names[0] for sep in ";\t|"):
        hint = "; columns must be separated by commas"
    else:
        lower = {n.lower(): n for n in names}
        near = [f"{lower[c.lower()]!r} for {c!r}" for c in missing if c.lower() in lower]
        if near:
            hint = f"; column names are case-sensitive ({', '.join(near)})"
    raise DataError(
        f"{path}: missing column(s) {', '.join(missing)}; a {kind} file needs {FORMATS[kind]} "
        f"(found: {found}){hint}"
    )


def _number(path: Path, line: int, col: str, cell: str) -> float:
    text = cell.strip()
    if not text:
        raise DataError(f"{path}, line {line}, column {col}: empty cell")
    try:
        value = finite_number(text, "non-finite value {}")
    except ValueError as why:
        raise DataError(f"{path}, line {line}, column {col}: {why}") from None
    if abs(value) > MAX_ABS_VALUE:
        raise DataError(
            f"{path}, line {line}, column {col}: {text} is out of range (|value| > 1e12)"
        )
    return value
