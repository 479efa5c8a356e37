"""Marker exports read into one raw form: per-row times or frame numbers, and per marker its
positions (NaN where the point was not tracked), in the file's own units.

Three layouts (docs/experiments.md says which parts come from which published description):

- ``plain``: a long table ``time_s,marker,x_px,y_px`` (or ``x_m,y_m``), optional
  ``likelihood``; one row per marker per frame;
- ``kinovea``: a wide table, a time column (``Time (ms)`` or ``Time (s)``) and one X and one Y
  column per tracked point, the unit in brackets in the header (``px``, ``mm``, ``cm``, ``m``);
  comma, semicolon or tab separated, decimal commas accepted with semicolons;
- ``deeplabcut``: DeepLabCut's CSV, three header rows ``scorer`` / ``bodyparts`` / ``coords``
  (``x, y, likelihood`` per body part), the first column the frame index.

Every size is bounded before parsing: at most ``MAX_TRACK_BYTES`` bytes and ``MAX_ROWS``
lines.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from undulate.config.loader import decode_text, finite_number
from undulate.errors import DataError

MAX_TRACK_BYTES = 64_000_000
MAX_ROWS = 2_000_000
UNITS_M = {"px": None, "pixel": None, "pixels": None, "mm": 1e-3, "cm": 1e-2, "m": 1.0}


@dataclass
class RawTracks:
    """What an export holds, before any cleaning (positions in ``unit``, NaN = not tracked)."""

    format: str
    positions: dict[str, np.ndarray]  # name -> (F, 2)
    time_s: np.ndarray | None = None  # (F,) the time of every row, or
    frame: np.ndarray | None = None  # (F,) the frame number of every row
    m_per_unit: float | None = None  # None: pixels, a scale is needed
    likelihood: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (F,), if given

    @property
    def n_rows(self) -> int:
        stamps = self.time_s if self.time_s is not None else self.frame
        assert stamps is not None
        return int(stamps.size)


def read_bounded_text(path: Path) -> str:
    """The text of a marker export, refused before parsing when too large or too long."""
    try:
        size = path.stat().st_size
        if size > MAX_TRACK_BYTES:
            raise DataError(
                f"{path}: {size / 1e6:.0f} MB, larger than {MAX_TRACK_BYTES // 1_000_000} MB; "
                "not a marker export (split the trial)"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise DataError(f"cannot read {path}: {exc.strerror or exc}") from None
    lines = data.count(b"\n")
    if lines > MAX_ROWS:
        raise DataError(f"{path}: {lines} lines, more than {MAX_ROWS}; split the trial")
    return decode_text(data, path, DataError, "a CSV text file")


def detect_format(text: str) -> str:
    """``deeplabcut`` (first cell ``scorer``), ``plain`` (a ``marker`` column) or ``kinovea``."""
    rows = [r for r in text.splitlines() if r.strip() and not r.lstrip().startswith("#")]
    if not rows:
        return "plain"
    first = rows[0]
    cells = [c.strip().strip('"').lower() for c in re.split(r"[,;\t]", first)]
    if cells and cells[0] == "scorer":
        return "deeplabcut"
    if "marker" in cells:
        return "plain"
    return "kinovea"


def read_tracks(path: Path, fmt: str) -> RawTracks:
    """Read a marker export of format ``fmt`` (``auto`` detects it)."""
    text = read_bounded_text(path)
    if fmt == "auto":
        fmt = detect_format(text)
    reader = {"plain": _read_plain, "kinovea": _read_kinovea, "deeplabcut": _read_deeplabcut}[fmt]
    raw = reader(text, path)
    if raw.n_rows < 2:
        raise DataError(f"{path}: {raw.n_rows} data rows; a trial needs many frames")
    return raw


def _number(cell: str, path: Path, row: int, column: str, decimal_comma: bool = False) -> float:
    cell = cell.strip().strip('"')
    if cell == "" or cell.lower() in ("nan", "na"):
        return math.nan
    if decimal_comma:
        cell = cell.replace(",", ".")
    try:
        return finite_number(cell, "{} is not finite")
    except ValueError as why:
        raise DataError(f"{path}: line {row}, column {column}: {why}") from None


def _strictly_increasing(stamps: np.ndarray, path: Path, what: str, lines: list[int]) -> None:
    steps = np.diff(stamps)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = int(bad[0])
        raise DataError(
            f"{path}: {what} is not increasing at line {lines[i + 1]} "
            f"({stamps[i]:g} then {stamps[i + 1]:g}); rows must be in time order, one per frame"
        )


# ---------------------------------------------------------------- plain
def _read_plain(text: str, path: Path) -> RawTracks:
    rows = list(csv.reader(io.StringIO(text)))
    header_at = next((i for i, r in enumerate(rows) if r and not r[0].startswith("#")), None)
    if header_at is None:
        raise DataError(f"{path}: empty file; expected the columns time_s,marker,x_px,y_px")
    header = [c.strip() for c in rows[header_at]]
    units = None
    for xcol, ycol, m_per in (("x_px", "y_px", None), ("x_m", "y_m", 1.0)):
        if xcol in header and ycol in header:
            units = (xcol, ycol, m_per)
    missing = [c for c in ("time_s", "marker") if c not in header]
    if missing or units is None:
        need = ", ".join(missing + ([] if units else ["x_px,y_px (or x_m,y_m)"]))
        raise DataError(
            f"{path}: plain track CSV needs the columns time_s,marker,x_px,y_px (or x_m,y_m); "
            f"missing {need} (it has: {', '.join(header[:8])})"
        )
    xcol, ycol, m_per = units
    it, im, ix, iy = (header.index(c) for c in ("time_s", "marker", xcol, ycol))
    il = header.index("likelihood") if "likelihood" in header else None
    per_marker: dict[str, list[tuple[float, float, float, float, int]]] = {}
    for n, row in enumerate(rows[header_at + 1 :], start=header_at + 2):
        if not row or not "".join(row).strip() or row[0].startswith("#"):
            continue
        if len(row) < len(header):
            raise DataError(f"{path}: line {n} has {len(row)} cells; the header has {len(header)}")
        t = _number(row[it], path, n, "time_s")
        if math.isnan(t):
            raise DataError(f"{path}: line {n}: time_s is empty")
        x, y = _number(row[ix], path, n, xcol), _number(row[iy], path, n, ycol)
        p = 1.0 if il is None else _number(row[il], path, n, "likelihood")
        per_marker.setdefault(row[im].strip(), []).append((t, x, y, p, n))
    if not per_marker:
        raise DataError(f"{path}: no data rows")
    for name, obs in per_marker.items():
        _strictly_increasing(
            np.array([o[0] for o in obs]), path, f"time_s of marker {name!r}", [o[4] for o in obs]
        )
    times = np.unique(np.concatenate([[o[0] for o in obs] for obs in per_marker.values()]))
    positions: dict[str, np.ndarray] = {}
    likelihood: dict[str, np.ndarray] = {}
    for name, obs in per_marker.items():
        xy = np.full((times.size, 2), math.nan)
        p = np.full(times.size, math.nan)
        idx = np.searchsorted(times, [o[0] for o in obs])
        xy[idx] = [(o[1], o[2]) for o in obs]
        p[idx] = [o[3] for o in obs]
        positions[name] = xy
        likelihood[name] = p
    return RawTracks(
        format="plain",
        positions=positions,
        time_s=times,
        m_per_unit=m_per,
        likelihood=likelihood if il is not None else {},
    )


# ---------------------------------------------------------------- kinovea
_AXIS = re.compile(r"^(?P<name>.*?)[\s/_.:-]*\b(?P<axis>[xy])\s*(?:\((?P<unit>[^)]*)\))?$", re.I)
_TIME = re.compile(r"^\s*time\s*(?:\((?P<unit>[^)]*)\))?\s*$", re.I)


def _delimiter(line: str) -> str:
    counts = {d: line.count(d) for d in (";", "\t", ",")}
    return max(counts, key=lambda d: counts[d])


def _read_kinovea(text: str, path: Path) -> RawTracks:
    lines = [ln for ln in text.splitlines()]
    start = next((i for i, ln in enumerate(lines) if ln.strip() and not ln.startswith("#")), None)
    if start is None:
        raise DataError(f"{path}: empty file; expected a Kinovea trajectory export")
    delim = _delimiter(lines[start])
    decimal_comma = delim != ","
    rows = list(csv.reader(io.StringIO("\n".join(lines[start:])), delimiter=delim))
    header = [c.strip() for c in rows[0]]
    while header and not header[-1]:  # a trailing delimiter
        header.pop()
    time_match = _TIME.match(header[0]) if header else None
    if not time_match:
        raise DataError(
            f"{path}: the first column must be the time ('Time (ms)' or 'Time (s)'), got "
            f"{header[0]!r}; is this a Kinovea trajectory export?"
        )
    t_unit = (time_match.group("unit") or "").strip().lower()
    t_factor = {"ms": 1e-3, "s": 1.0}.get(t_unit)
    if t_factor is None:
        raise DataError(
            f"{path}: time unit {t_unit or 'missing'!r} in {header[0]!r}; export the time in "
            "milliseconds or seconds, the header saying which: 'Time (ms)' or 'Time (s)'"
        )
    columns: dict[str, dict[str, int]] = {}
    unit: str | None = None
    for j, cell in enumerate(header[1:], start=1):
        m = _AXIS.match(cell)
        if not m or not m.group("name").strip():
            raise DataError(
                f"{path}: column {j + 1} {cell!r} is not '<point> X (unit)' or '<point> Y (unit)'"
            )
        u = (m.group("unit") or "px").strip().lower()
        if u not in UNITS_M:
            raise DataError(f"{path}: column {cell!r}: unit {u!r} not one of px, mm, cm, m")
        if unit is not None and u != unit:
            raise DataError(f"{path}: columns in two units ({unit} and {u}); export one unit")
        unit = u
        columns.setdefault(m.group("name").strip(), {})[m.group("axis").lower()] = j
    if not columns:
        raise DataError(f"{path}: no X/Y columns after the time column")
    for name, axes in columns.items():
        if set(axes) != {"x", "y"}:
            raise DataError(f"{path}: point {name!r} has no {'y' if 'x' in axes else 'x'} column")
    times: list[float] = []
    line_numbers: list[int] = []
    values: list[list[float]] = []
    for n, given in enumerate(rows[1:], start=start + 2):
        if not given or not "".join(given).strip():
            continue
        cells = list(given)
        while len(cells) > len(header) and not cells[-1].strip():
            cells.pop()  # a trailing delimiter
        if len(cells) > len(header):
            raise DataError(
                f"{path}: line {n} has {len(cells)} cells; the header has {len(header)}"
            )
        row = cells + [""] * (len(header) - len(cells))  # untracked cells may be left off
        t = _number(row[0], path, n, header[0], decimal_comma)
        if math.isnan(t):
            raise DataError(f"{path}: line {n}: the time is empty")
        times.append(t * t_factor)
        line_numbers.append(n)
        values.append(
            [_number(c, path, n, header[k + 1], decimal_comma) for k, c in enumerate(row[1:])]
        )
    t_arr = np.array(times)
    _strictly_increasing(t_arr, path, "the time", line_numbers)
    table = np.array(values, dtype=float).reshape(len(values), len(header) - 1)
    positions = {
        name: np.stack([table[:, axes["x"] - 1], table[:, axes["y"] - 1]], axis=1)
        for name, axes in columns.items()
    }
    return RawTracks(
        format="kinovea", positions=positions, time_s=t_arr, m_per_unit=UNITS_M[unit or "px"]
    )


# ---------------------------------------------------------------- deeplabcut
def _read_deeplabcut(text: str, path: Path) -> RawTracks:
    rows = list(csv.reader(io.StringIO(text)))
    if len(rows) < 4 or [r[0].strip().lower() if r else "" for r in rows[:3]] != [
        "scorer",
        "bodyparts",
        "coords",
    ]:
        first = [r[0] if r else "" for r in rows[:4]]
        if len(first) > 1 and first[1].strip().lower() == "individuals":
            raise DataError(
                f"{path}: a multi-animal DeepLabCut file (an 'individuals' row); export one "
                "animal, or convert it to the plain format"
            )
        raise DataError(
            f"{path}: a DeepLabCut CSV starts with the rows scorer, bodyparts, coords; got "
            f"{', '.join(repr(c) for c in first[:3])}"
        )
    parts, coords = rows[1], rows[2]
    if len(parts) != len(coords):
        raise DataError(f"{path}: the bodyparts and coords rows differ in length")
    columns: dict[str, dict[str, int]] = {}
    for j in range(1, len(parts)):
        coord = coords[j].strip().lower()
        if coord not in ("x", "y", "likelihood"):
            raise DataError(
                f"{path}: coords row, column {j + 1}: {coords[j]!r} is not x, y or likelihood"
            )
        columns.setdefault(parts[j].strip(), {})[coord] = j
    for name, axes in columns.items():
        if set(axes) != {"x", "y", "likelihood"}:
            raise DataError(
                f"{path}: body part {name!r} lacks {sorted({'x', 'y', 'likelihood'} - set(axes))}"
            )
    frames, line_numbers, values = [], [], []
    width = len(parts)
    for n, row in enumerate(rows[3:], start=4):
        if not row or not "".join(row).strip():
            continue
        if len(row) != width:
            raise DataError(f"{path}: line {n} has {len(row)} cells; the header has {width}")
        frames.append(_number(row[0], path, n, "frame index"))
        line_numbers.append(n)
        values.append(
            [_number(c, path, n, f"{parts[k + 1]} {coords[k + 1]}") for k, c in enumerate(row[1:])]
        )
    f_arr = np.array(frames)
    if np.isnan(f_arr).any() or np.any(f_arr != np.round(f_arr)):
        raise DataError(f"{path}: the first column must be the frame index (whole numbers)")
    _strictly_increasing(f_arr, path, "the frame index", line_numbers)
    table = np.array(values, dtype=float).reshape(len(values), width - 1)
    positions, likelihoods = {}, {}
    for name, axes in columns.items():
        positions[name] = np.stack([table[:, axes["x"] - 1], table[:, axes["y"] - 1]], axis=1)
        likelihoods[name] = table[:, axes["likelihood"] - 1]
    return RawTracks(
        format="deeplabcut",
        positions=positions,
        frame=f_arr.astype(np.int64),
        likelihood=likelihoods,
    )
