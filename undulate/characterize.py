"""Joint materials and substrates from bench-test data (docs/model.md §4, §5).

Three fits, each a pure function of arrays that returns a frozen dataclass:

- :func:`fit_stiffness`: cantilever test. Force against tip deflection, least squares through
  the origin ``F = c v``; the equivalent bending stiffness is ``k = c l^2 / 3``.
- :func:`fit_damping`: free-decay trace. Peak-to-peak amplitudes ``a_i`` of successive
  oscillations, logarithmic decrement ``delta = (1/n) ln(a_1 / a_{n+1})``, damping ratio
  ``zeta = delta / sqrt(4 pi^2 + delta^2)``, damping ``b = 2 zeta sqrt(k I)``, ``I = m l^2 / 3``.
- :func:`fit_friction`: pulling tests at constant speeds. ``mu`` per sample, averaged per speed;
  ``constant``, ``linear`` and ``exp_plateau`` laws fitted to the per-speed means, the best one
  by AIC.

:func:`read_bench_csv` turns any file into validated columns or one :class:`DataError`.
The ``characterize_*`` functions (keyword-only) add the file side: they write a material or
substrate YAML that validates against :mod:`undulate.config`, a figure and ``fit.json``, and
return a result whose :meth:`report` is the summary the CLI prints. Nothing here prints.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from undulate.errors import ConfigError, DataError

Kind = Literal["stiffness", "damping", "friction"]
LawName = Literal["constant", "linear", "exp_plateau"]
LAWS: tuple[LawName, ...] = ("constant", "linear", "exp_plateau")
DIRECTIONS = ("normal", "tangential")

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


# =========================================================================== reading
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
    text = _decode(path, raw)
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
        return path.read_bytes()
    except OSError as exc:
        raise DataError(f"cannot read data file {path}: {exc.strerror or exc}") from None


def _decode(path: Path, raw: bytes) -> str:
    if b"\x00" in raw:
        raise DataError(f"{path}: binary content (NUL bytes); expected a CSV text file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(
            f"{path}: not UTF-8 text (undecodable byte at offset {exc.start}); expected a CSV "
            "text file"
        ) from None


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
        value = float(text)
    except ValueError:
        shown = text if len(text) <= 30 else text[:27] + "..."
        raise DataError(f"{path}, line {line}, column {col}: {shown!r} is not a number") from None
    if not math.isfinite(value):
        raise DataError(f"{path}, line {line}, column {col}: non-finite value {text!r}")
    if abs(value) > MAX_ABS_VALUE:
        raise DataError(
            f"{path}, line {line}, column {col}: {text} is out of range (|value| > 1e12)"
        )
    return value


# =========================================================================== helpers
def _positive_option(name: str, value: float) -> float:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise DataError(f"{name} must be a positive finite number (got {value})")
    return float(value)


def _r2(y: np.ndarray, residual: np.ndarray) -> float:
    """Coefficient of determination ``1 - RSS/TSS`` about the mean (NaN if ``y`` is constant)."""
    tss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum(residual**2)) / tss if tss > 0 else math.nan


def _numerics(what: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Run a fit with floating-point errors raised, and report them as one DataError."""

    def wrap(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def inner(*args: Any, **kwargs: Any) -> Any:
            try:
                with np.errstate(all="raise", under="ignore"):
                    return func(*args, **kwargs)
            except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
                raise DataError(f"{what}: numerical failure on this data ({exc})") from None

        return inner

    return wrap


def _sig(value: float, digits: int = 6) -> float:
    """Round to ``digits`` significant digits for the YAML (fit.json keeps full precision)."""
    return float(f"{value:.{digits}g}")


def _pm(value: float, se: float) -> str:
    return f"{value:.4g} ± {se:.2g}" if math.isfinite(se) else f"{value:.4g} (no SE)"


# =========================================================================== stiffness
@dataclass(frozen=True)
class SpecimenStiffness:
    specimen: str
    n_points: int
    stiffness_N_m_per_rad: float
    stiffness_se_N_m_per_rad: float
    r2: float


@dataclass(frozen=True)
class StiffnessFit:
    """Cantilever fit ``F = c v`` (through the origin); ``k = c l^2 / 3``.

    ``slope_se`` is the regression standard error with ``n - 1`` degrees of freedom; ``r2`` is
    taken about the mean force (it can be low when the loads span a narrow range). With a
    ``specimen`` column each specimen is also fitted alone; the main fit uses every point.
    """

    length_m: float
    n_points: int
    slope_N_per_m: float
    slope_se_N_per_m: float
    stiffness_N_m_per_rad: float
    stiffness_se_N_m_per_rad: float
    r2: float
    specimens: tuple[SpecimenStiffness, ...] = ()
    specimen_spread_N_m_per_rad: float = math.nan
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _through_origin(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares slope through the origin, its standard error and R^2."""
    sxx = float(np.sum(x * x))
    if not sxx > 0:
        raise DataError("deflections too small to fit (sum of squares is zero)")
    c = float(np.sum(x * y)) / sxx
    resid = y - c * x
    n = x.size
    se = math.sqrt(float(np.sum(resid**2)) / (n - 1) / sxx) if n > 1 else math.nan
    return c, se, _r2(y, resid)


@_numerics("stiffness fit")
def fit_stiffness(
    force_N: np.ndarray,
    deflection_m: np.ndarray,
    *,
    length_m: float,
    specimen: np.ndarray | None = None,
    lines: Callable[[np.ndarray], str] | None = None,
) -> StiffnessFit:
    """Equivalent bending stiffness from a cantilever test (docs/model.md §4).

    Parameters
    ----------
    force_N, deflection_m : (n,) arrays
        Force at the free end and the deflection there, one row per sample.
    length_m : float
        Specimen (free) length ``l``.
    specimen : (n,) array of str, optional
        Specimen or repeat label; each label is also fitted on its own.
    lines : callable, optional
        Maps a boolean mask to file line numbers, for error messages.
    """
    length_m = _positive_option("--length", length_m)
    f = np.asarray(force_N, dtype=np.float64)
    v = np.asarray(deflection_m, dtype=np.float64)
    where = lines or (
        lambda mask: ", ".join(str(int(i) + 1) for i in np.flatnonzero(mask)[:5]) + " (rows)"
    )
    if f.shape != v.shape or f.ndim != 1:
        raise DataError("force and deflection must be 1-D arrays of the same length")
    if f.size < 3:
        raise DataError(f"too few points for a stiffness fit: {f.size}, need at least 3")
    bad = ~(v > 0)
    if bad.any():
        raise DataError(
            f"non-positive deflection_m at line(s) {where(bad)}: deflections must be > 0 "
            "(measured from the unloaded position, in metres)"
        )
    if np.unique(v).size < 2:
        raise DataError(
            "too few distinct deflections for a stiffness fit: need at least 2 load levels"
        )
    c, c_se, r2 = _through_origin(v, f)
    if not c > 0:
        raise DataError(f"the force does not increase with deflection (fitted slope {c:.3g} N/m)")
    scale = length_m**2 / 3.0
    notes: list[str] = []
    specimens: list[SpecimenStiffness] = []
    spread = math.nan
    if specimen is not None:
        labels = np.asarray(specimen, dtype=str)
        for label in dict.fromkeys(labels.tolist()):
            sel = labels == label
            if sel.sum() < 2 or np.unique(v[sel]).size < 2:
                notes.append(f"specimen {label!r}: fewer than 2 load levels, not fitted on its own")
                continue
            cs, cs_se, r2s = _through_origin(v[sel], f[sel])
            specimens.append(
                SpecimenStiffness(label, int(sel.sum()), cs * scale, cs_se * scale, r2s)
            )
        if len(specimens) >= 2:
            ks = np.array([s.stiffness_N_m_per_rad for s in specimens])
            spread = float(np.std(ks, ddof=1))
            notes.append(
                f"specimen-to-specimen spread {spread:.2g} N m/rad "
                f"({100 * spread / (c * scale):.1f} %); "
                "the standard error of k does not include it"
            )
    if math.isfinite(r2) and r2 < 0.95:
        notes.append(f"R^2 = {r2:.3f}: force-deflection is far from linear; check the data")
    if v.max() > 0.5:
        notes.append("deflections above 0.5 m: deflection_m must be in metres")
    return StiffnessFit(
        length_m=length_m,
        n_points=int(f.size),
        slope_N_per_m=c,
        slope_se_N_per_m=c_se,
        stiffness_N_m_per_rad=c * scale,
        stiffness_se_N_m_per_rad=c_se * scale,
        r2=r2,
        specimens=tuple(specimens),
        specimen_spread_N_m_per_rad=spread,
        notes=tuple(notes),
    )


# =========================================================================== damping
@dataclass(frozen=True)
class DampingFit:
    """Free-decay analysis (docs/model.md §4).

    ``peak_*``/``trough_*`` are the (sinusoid-refined) extrema of the cycles used, in the trace
    after removing ``offset``; ``amplitudes`` are the peak-to-peak amplitudes ``a_1 .. a_{n+1}``
    (each peak minus the trough after it). ``log_decrement`` is the two-point value over
    ``cycles`` oscillations; ``log_decrement_fit`` the slope of ``ln a_i`` against ``i`` (the
    robustness check). ``log_decrement_se`` propagates the amplitude scatter about the fitted
    exponential to the two end amplitudes; the other SEs follow from it.
    """

    signal_column: str
    offset: float
    cycles: int
    peak_times_s: np.ndarray
    peak_values: np.ndarray
    trough_times_s: np.ndarray
    trough_values: np.ndarray
    amplitudes: np.ndarray
    log_decrement: float
    log_decrement_se: float
    log_decrement_fit: float
    log_decrement_fit_se: float
    log_fit_intercept: float
    log_fit_r2: float
    damping_ratio: float
    damping_ratio_se: float
    stiffness_N_m_per_rad: float
    mass_kg: float
    length_m: float
    inertia_kg_m2: float
    damping_N_m_s_per_rad: float
    damping_se_N_m_s_per_rad: float
    damped_period_s: float
    damped_period_se_s: float
    damped_frequency_hz: float
    damped_omega_rad_s: float
    natural_omega_rad_s: float
    model_omega_rad_s: float
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Every field, with the signal's unit (m or rad) in the names of signal-valued ones."""
        unit = "rad" if self.signal_column == "angle_rad" else "m"
        rename = {
            "offset": f"rest_offset_{unit}",
            "peak_values": f"peak_values_{unit}",
            "trough_values": f"trough_values_{unit}",
            "amplitudes": f"peak_to_peak_amplitudes_{unit}",
        }
        return {
            rename.get(k, k): (v.tolist() if isinstance(v, np.ndarray) else v)
            for k, v in asdict(self).items()
        }


def _refine_extremum(
    t: np.ndarray, y: np.ndarray, i: int, omega: float, sign: float
) -> tuple[float, float]:
    """Time and value of the extremum near sample ``i`` from a local least-squares sinusoid.

    ``y ~ c0 + c1 cos(omega s) + c2 sin(omega s)``, ``s = t - t_i``, over a quarter period each
    side: every sample of the half-cycle contributes, so the value is far less noisy (and less
    biased upwards by picking the largest noisy sample) than the sample itself. The decay within
    the window scales every cycle alike and so cancels in amplitude ratios.
    """
    quarter = 0.5 * math.pi / omega
    sel = np.abs(t - t[i]) <= quarter
    if sel.sum() < 5:
        return float(t[i]), float(y[i])
    s = t[sel] - t[i]
    design = np.column_stack([np.ones_like(s), np.cos(omega * s), np.sin(omega * s)])
    c0, c1, c2 = np.linalg.lstsq(design, y[sel], rcond=None)[0]
    radius = math.hypot(c1, c2)
    phase = math.atan2(c2, c1) if sign > 0 else math.atan2(-c2, -c1)
    shift = phase / omega
    if not abs(shift) <= quarter:
        return float(t[i]), float(y[i])
    return float(t[i] + shift), float(c0 + sign * radius)


def _cycles_from_extrema(
    t: np.ndarray, y: np.ndarray, peaks: np.ndarray, troughs: np.ndarray
) -> tuple[list[int], list[int]]:
    """The first run of regular oscillations: each peak with the trough after it.

    Stops at the first peak whose spacing from the previous one is off the median period by
    more than 30 % (noise peaks in the tail, a second release, the end of the trace).
    """
    if peaks.size < 2:
        return [], []
    period = float(np.median(np.diff(t[peaks])))
    pairs_p, pairs_t = [], []
    for j, p in enumerate(peaks):
        if j > 0 and not 0.7 * period < t[p] - t[peaks[j - 1]] < 1.3 * period:
            break
        nxt = peaks[j + 1] if j + 1 < peaks.size else y.size
        between = troughs[(troughs > p) & (troughs < nxt)]
        if between.size == 0:
            break
        tr = int(between[np.argmin(y[between])])
        if not 0.2 * period < t[tr] - t[p] < 0.8 * period:
            break
        pairs_p.append(int(p))
        pairs_t.append(tr)
    return pairs_p, pairs_t


@_numerics("damping fit")
def fit_damping(
    time_s: np.ndarray,
    signal: np.ndarray,
    *,
    stiffness_N_m_per_rad: float,
    mass_kg: float,
    length_m: float,
    cycles: int | None = None,
    signal_column: str = "displacement_m",
) -> DampingFit:
    """Damping of a joint specimen from a free-decay trace (docs/model.md §4).

    The rest offset (first the median of the last 20 % of the trace, then fitted to the
    extrema with the decay envelope) is removed; peaks and troughs are
    found with :func:`scipy.signal.find_peaks` at a prominence of
    ``max(2 % of the trace's range, 8 noise sigma)`` and refined by a local least-squares
    sinusoid over half a period.

    Parameters
    ----------
    time_s, signal : (n,) arrays
        Strictly increasing times and the tip displacement (m) or angle (rad).
    stiffness_N_m_per_rad, mass_kg, length_m : float
        ``k`` of the specimen, its mass ``m`` and length ``l`` (``I = m l^2 / 3``).
    cycles : int, optional
        ``n``, the oscillations between the two amplitudes of the decrement (default: all).
    """
    from scipy.signal import find_peaks

    k = _positive_option("--stiffness", stiffness_N_m_per_rad)
    m = _positive_option("--mass", mass_kg)
    length = _positive_option("--length", length_m)
    t = np.asarray(time_s, dtype=np.float64)
    x = np.asarray(signal, dtype=np.float64)
    if t.shape != x.shape or t.ndim != 1:
        raise DataError("time and signal must be 1-D arrays of the same length")
    if t.size < 20:
        raise DataError(f"too few samples for a free-decay trace: {t.size}, need at least 20")
    if not np.all(np.diff(t) > 0):
        i = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise DataError(f"time_s must be strictly increasing (row {i + 2} of the data is not)")
    tail = x[int(0.8 * x.size) :]
    offset = float(np.median(tail))
    y = x - offset
    p2p_range = float(y.max() - y.min())
    if not p2p_range > 0:
        raise DataError("the trace is constant: no oscillation to analyse")
    # noise from second differences (a smooth trace sampled finely has almost none), capped by
    # the scatter of the tail, which is noise once the oscillation has died out
    d2 = y[2:] - 2 * y[1:-1] + y[:-2]
    sigma_d2 = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    sigma = min(sigma_d2, float(np.std(tail)))
    prominence = min(max(0.02 * p2p_range, 8.0 * sigma), 0.25 * p2p_range)
    peaks, _ = find_peaks(y, prominence=prominence)
    troughs, _ = find_peaks(-y, prominence=prominence)
    idx_p, idx_t = _cycles_from_extrema(t, y, peaks, troughs)
    if len(idx_p) < 3:
        raise DataError(
            f"too few oscillation peaks: found {len(idx_p)} regular cycle(s), need at least 3 "
            "(is the trace overdamped, too short, or not a free decay?)"
        )
    samples_per_period = (idx_p[-1] - idx_p[0]) / (len(idx_p) - 1)
    if samples_per_period < 6:
        raise DataError(
            f"only {samples_per_period:.1f} samples per oscillation; record at a higher frame "
            "rate (>= 6)"
        )
    omega_guess = 2 * math.pi * (len(idx_p) - 1) / float(t[idx_p[-1]] - t[idx_p[0]])
    pk = np.array([_refine_extremum(t, y, i, omega_guess, +1.0) for i in idx_p])
    tr = np.array([_refine_extremum(t, y, i, omega_guess, -1.0) for i in idx_t])
    amplitudes_all = pk[:, 1] - tr[:, 1]
    available = amplitudes_all.size - 1
    n = available if cycles is None else int(cycles)
    if n < 2:
        raise DataError(f"--cycles must be at least 2 (got {n})")
    if n > available:
        raise DataError(
            f"--cycles {n}: the trace has only {available} full cycles between detected peaks"
        )
    a = amplitudes_all[: n + 1]
    pk, tr = pk[: n + 1], tr[: n + 1]
    if not np.all(a > 0):
        raise DataError("non-positive peak-to-peak amplitude; the trace is not a clean oscillation")
    ratio = math.log(a[0] / a[-1])
    # robustness check: straight line through ln a_i against the cycle number
    i = np.arange(a.size, dtype=np.float64)
    design = np.column_stack([np.ones_like(i), i])
    (c0, c1), *_ = np.linalg.lstsq(design, np.log(a), rcond=None)
    resid_log = np.log(a) - (c0 + c1 * i)
    dof = a.size - 2
    s_log = math.sqrt(float(np.sum(resid_log**2)) / dof)
    sii = float(np.sum((i - i.mean()) ** 2))
    delta_fit, delta_fit_se = float(-c1), s_log / math.sqrt(sii)
    # amplitude noise about the fitted exponential, propagated to ln(a_1 / a_{n+1})
    sigma_a = math.sqrt(float(np.sum((a - np.exp(c0 + c1 * i)) ** 2)) / dof)
    ratio_se = math.hypot(sigma_a / a[0], sigma_a / a[-1])
    if not ratio > max(0.01, 2.0 * ratio_se) or not delta_fit > 0:
        raise DataError(
            f"the trace does not decay: peak-to-peak amplitude {a[0]:.3g} -> {a[-1]:.3g} over {n} "
            "cycles "
            f"(ln ratio {ratio:.3g} ± {ratio_se:.2g}); a free-decay test needs a decaying "
            "oscillation"
        )
    delta, delta_se = ratio / n, ratio_se / n
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    zeta_se = 4 * math.pi**2 / (4 * math.pi**2 + delta**2) ** 1.5 * delta_se
    inertia = m * length * length / 3.0
    root = math.sqrt(k * inertia)
    # damped period from the peak (and trough) times: slope against the cycle number
    times = np.concatenate([pk[:, 0], tr[:, 0]])
    design_t = np.column_stack(
        [np.ones(2 * a.size), np.concatenate([i, i]), np.r_[np.zeros(a.size), np.ones(a.size)]]
    )
    coef_t, *_ = np.linalg.lstsq(design_t, times, rcond=None)
    resid_t = times - design_t @ coef_t
    cov_t = np.linalg.inv(design_t.T @ design_t) * float(np.sum(resid_t**2)) / (times.size - 3)
    period, period_se = float(coef_t[1]), math.sqrt(max(float(cov_t[1, 1]), 0.0))
    # rest offset fitted to the extrema: e_j = o +- C exp(-delta (t_j - t_1) / T), linear in (o, C);
    # the median of the tail is biased while the oscillation is still alive at the end
    decay = np.exp(-delta_fit * (times - times[0]) / period)
    signs = np.r_[np.ones(a.size), -np.ones(a.size)]
    values = np.concatenate([pk[:, 1], tr[:, 1]])
    (shift, _), *_ = np.linalg.lstsq(
        np.column_stack([np.ones_like(decay), signs * decay]), values, rcond=None
    )
    offset += float(shift)
    pk[:, 1] -= shift
    tr[:, 1] -= shift
    omega_d = 2 * math.pi / period
    omega_n = omega_d / math.sqrt(1 - zeta**2)
    omega_model = math.sqrt(k / inertia)
    notes = []
    if abs(delta - delta_fit) > max(3 * math.hypot(delta_se, delta_fit_se), 0.1 * delta):
        notes.append(
            f"two-point decrement {delta:.4g} and log-fit slope {delta_fit:.4g} disagree: "
            "amplitude-dependent damping, drift or noise; inspect the figure or set --cycles"
        )
    if not 0.7 < omega_n / omega_model < 1.3:
        notes.append(
            f"measured natural frequency {omega_n:.4g} rad/s differs from sqrt(k/I) = "
            f"{omega_model:.4g} "
            "rad/s by more than 30 %: check --stiffness, --mass, --length (I = m l^2/3 ignores "
            "tip masses)"
        )
    return DampingFit(
        signal_column=signal_column,
        offset=offset,
        cycles=n,
        peak_times_s=pk[:, 0],
        peak_values=pk[:, 1],
        trough_times_s=tr[:, 0],
        trough_values=tr[:, 1],
        amplitudes=a,
        log_decrement=delta,
        log_decrement_se=delta_se,
        log_decrement_fit=delta_fit,
        log_decrement_fit_se=delta_fit_se,
        log_fit_intercept=float(c0),
        log_fit_r2=_r2(np.log(a), resid_log),
        damping_ratio=zeta,
        damping_ratio_se=zeta_se,
        stiffness_N_m_per_rad=k,
        mass_kg=m,
        length_m=length,
        inertia_kg_m2=inertia,
        damping_N_m_s_per_rad=2 * zeta * root,
        damping_se_N_m_s_per_rad=2 * zeta_se * root,
        damped_period_s=period,
        damped_period_se_s=period_se,
        damped_frequency_hz=1.0 / period,
        damped_omega_rad_s=omega_d,
        natural_omega_rad_s=omega_n,
        model_omega_rad_s=omega_model,
        notes=tuple(notes),
    )


# =========================================================================== friction
PARAMETERS: dict[str, tuple[str, ...]] = {
    "constant": ("mu0",),
    "linear": ("mu0", "slope_s_per_m"),
    "exp_plateau": ("mu0", "mu_inf", "v_c_m_s"),
}


def law_mu(law: str, params: dict[str, float], speed_m_s: np.ndarray) -> np.ndarray:
    """``mu(v)`` of a fitted law (docs/model.md §5; the linear law unclipped)."""
    v = np.asarray(speed_m_s, dtype=np.float64)
    if law == "constant":
        return np.full_like(v, params["mu0"])
    if law == "linear":
        return params["mu0"] + params["slope_s_per_m"] * v
    if law == "exp_plateau":
        with np.errstate(under="ignore"):
            return params["mu_inf"] - (params["mu_inf"] - params["mu0"]) * np.exp(
                -v / params["v_c_m_s"]
            )
    raise DataError(f"unknown friction law {law!r}; allowed: {', '.join(LAWS)}")


def _model(law: str) -> Callable[..., np.ndarray]:
    names = PARAMETERS[law]
    return lambda v, *p: law_mu(law, dict(zip(names, p)), v)


@dataclass(frozen=True)
class LawFit:
    """One law fitted to the per-speed means. ``fitted`` is False with a ``message`` if not.

    ``se`` are curve_fit's standard errors (covariance scaled by the residual variance); with
    few speeds they follow a t distribution with ``dof = n_speeds - n_params`` (e.g. 5 for an
    exp_plateau fit to 8 speeds: 95 % intervals are +-2.6 SE).
    """

    law: str
    fitted: bool
    params: dict[str, float] = field(default_factory=dict)
    se: dict[str, float] = field(default_factory=dict)
    rss: float = math.nan
    r2: float = math.nan
    aic: float = math.nan
    dof: int = 0
    message: str = ""

    @property
    def n_params(self) -> int:
        return len(PARAMETERS[self.law])


@dataclass(frozen=True)
class FrictionFit:
    """Friction coefficient against speed: samples, per-speed statistics, law fits, the choice.

    ``mu_std`` is the sample standard deviation per speed (NaN for a single sample). AIC is
    ``n ln(RSS/n) + 2p`` over the ``n`` per-speed means; ``best`` has the lowest AIC unless the
    law was forced (``forced``).
    """

    speed_m_s: np.ndarray
    mu: np.ndarray
    speeds_m_s: np.ndarray
    mu_mean: np.ndarray
    mu_std: np.ndarray
    counts: np.ndarray
    laws: dict[str, LawFit]
    best: str
    forced: bool
    notes: tuple[str, ...] = ()

    @property
    def best_fit(self) -> LawFit:
        return self.laws[self.best]

    def to_dict(self) -> dict[str, Any]:
        return {
            "per_speed": [
                {"speed_m_s": float(v), "mu_mean": float(mm), "mu_std": float(sd), "count": int(c)}
                for v, mm, sd, c in zip(self.speeds_m_s, self.mu_mean, self.mu_std, self.counts)
            ],
            "laws": {name: asdict(f) for name, f in self.laws.items()},
            "best": self.best,
            "forced": self.forced,
            "notes": list(self.notes),
        }


def _fit_law(law: str, v: np.ndarray, mu: np.ndarray) -> LawFit:
    """curve_fit with bounds (mu >= 0, v_c > 0) from several starts; failure is data."""
    from scipy.optimize import OptimizeWarning, curve_fit

    names = PARAMETERS[law]
    p = len(names)
    n = v.size
    if n <= p:
        return LawFit(law, False, message=f"needs at least {p + 1} speeds, the data has {n}")
    vmax = float(v.max())
    vpos = v[v > 0]
    vmin = float(vpos.min()) if vpos.size else vmax
    lo_mu, hi_mu = float(mu[np.argmin(v)]), float(mu[np.argmax(v)])
    if law == "constant":
        bounds = ([0.0], [10.0])
        starts = [[float(np.clip(mu.mean(), 0.0, 10.0))]]
    elif law == "linear":
        bounds = ([0.0, -1e3], [10.0, 1e3])
        slope = (hi_mu - lo_mu) / (vmax - float(v.min())) if vmax > v.min() else 0.0
        starts = [
            [
                float(np.clip(lo_mu - slope * float(v.min()), 0.0, 10.0)),
                float(np.clip(slope, -1e3, 1e3)),
            ]
        ]
    else:
        vc_lo, vc_hi = max(1e-3 * vmin, 1e-9), min(100.0, 100.0 * vmax)
        bounds = ([0.0, 0.0, vc_lo], [10.0, 10.0, vc_hi])
        guesses = (
            np.geomspace(max(0.2 * vmin, vc_lo), min(2.0 * vmax, vc_hi), 6) if vmax > 0 else [1.0]
        )
        starts = [[np.clip(lo_mu, 0, 10), np.clip(hi_mu, 0, 10), float(g)] for g in guesses]
    lower, upper = np.array(bounds[0]), np.array(bounds[1])
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    message = ""
    for p0 in starts:
        x0 = np.clip(np.asarray(p0, dtype=np.float64), lower, upper)
        x0 = np.where(x0 <= lower, lower + 1e-9 * np.maximum(1.0, np.abs(lower)), x0)
        x0 = np.where(x0 >= upper, upper - 1e-9 * np.maximum(1.0, np.abs(upper)), x0)
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("error", OptimizeWarning)
                warnings.simplefilter("error", RuntimeWarning)
                popt, pcov = curve_fit(_model(law), v, mu, p0=x0, bounds=bounds, maxfev=2000)
        except (
            RuntimeError,
            ValueError,
            OptimizeWarning,
            RuntimeWarning,
            FloatingPointError,
            np.linalg.LinAlgError,
        ) as exc:
            message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            continue
        with np.errstate(all="ignore"):
            rss = float(np.sum((mu - _model(law)(v, *popt)) ** 2))
        if not (np.all(np.isfinite(popt)) and math.isfinite(rss)):
            message = "non-finite parameters"
            continue
        if best is None or rss < best[0]:
            best = (rss, popt, pcov)
    if best is None:
        return LawFit(law, False, message=f"fit failed ({message})")
    rss, popt, pcov = best
    se = (
        np.sqrt(np.diag(pcov))
        if np.all(np.isfinite(np.diag(pcov))) and np.all(np.diag(pcov) >= 0)
        else None
    )
    if se is None or not np.all(np.isfinite(se)):
        return LawFit(
            law,
            False,
            message="parameters not identifiable from these speeds (singular covariance)",
        )
    r2 = _r2(mu, mu - _model(law)(v, *popt))
    rss_floor = max(rss, n * 1e-24)  # a perfect fit must not give AIC = -inf
    aic = n * math.log(rss_floor / n) + 2 * p
    at_bound = [
        nm
        for nm, val, lo, hi in zip(names, popt, lower, upper)
        if nm != "mu0" and (val <= lo * (1 + 1e-6) or val >= hi * (1 - 1e-6))
    ]
    msg = f"{', '.join(at_bound)} at its bound" if at_bound else ""
    return LawFit(
        law,
        True,
        params={nm: float(val) for nm, val in zip(names, popt)},
        se={nm: float(s) for nm, s in zip(names, se)},
        rss=rss,
        r2=r2,
        aic=aic,
        dof=n - p,
        message=msg,
    )


def friction_samples(data: BenchData) -> np.ndarray:
    """``mu`` per sample: the ``mu`` column, or ``force_N / weight_N`` (checked: 0 <= mu <= 10)."""
    cols = data.columns
    if "mu" in cols:
        mu = cols["mu"]
        what = "mu"
    else:
        force, weight = cols["force_N"], cols["weight_N"]
        bad = ~(weight > 0)
        if bad.any():
            raise DataError(f"{data.path}: non-positive weight_N at line(s) {data.lines(bad)}")
        bad = force < 0
        if bad.any():
            raise DataError(
                f"{data.path}: negative force_N at line(s) {data.lines(bad)} (give the magnitude "
                "of the pulling force)"
            )
        with np.errstate(all="ignore"):
            mu = force / weight
        what = "force_N / weight_N"
    bad = mu < 0
    if bad.any():
        raise DataError(f"{data.path}: negative {what} at line(s) {data.lines(bad)}")
    bad = ~(mu <= 10.0)
    if bad.any():
        raise DataError(
            f"{data.path}: friction coefficient {what} above 10 at line(s) {data.lines(bad)}; "
            "check the units"
        )
    return mu


@_numerics("friction fit")
def fit_friction(speed_m_s: np.ndarray, mu: np.ndarray, *, law: str | None = None) -> FrictionFit:
    """Friction coefficient laws from constant-speed pulling tests (docs/model.md §5).

    Rows with the same ``speed_m_s`` value form one speed; each law is fitted (unweighted) to
    the per-speed means. ``law`` forces the choice; otherwise the lowest AIC wins (ties go to
    the law with fewer parameters).
    """
    v = np.asarray(speed_m_s, dtype=np.float64)
    m = np.asarray(mu, dtype=np.float64)
    if v.shape != m.shape or v.ndim != 1:
        raise DataError("speed and mu must be 1-D arrays of the same length")
    if law is not None and law not in LAWS:
        raise DataError(f"--law {law!r}: allowed: {', '.join(LAWS)}")
    if np.any(v < 0):
        raise DataError("negative speed_m_s: give the magnitude of the pulling speed")
    if np.any(m < 0):
        raise DataError("negative friction coefficient")
    speeds, inverse, counts = np.unique(v, return_inverse=True, return_counts=True)
    if speeds.size < 3:
        raise DataError(
            f"too few speeds for a friction fit: {speeds.size} distinct speed_m_s value(s), need "
            "at least 3"
        )
    sums = np.bincount(inverse, weights=m)
    means = sums / counts
    sq = np.bincount(inverse, weights=(m - means[inverse]) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        stds = np.where(counts > 1, np.sqrt(sq / np.maximum(counts - 1, 1)), math.nan)
    fits = {name: _fit_law(name, speeds, means) for name in LAWS}
    if law is not None:
        if not fits[law].fitted:
            raise DataError(f"cannot fit the {law} law to this data: {fits[law].message}")
        best = law
    else:
        candidates = [f for f in fits.values() if f.fitted]
        if not candidates:
            raise DataError("no friction law could be fitted to this data")
        best = min(candidates, key=lambda f: (f.aic, f.n_params)).law
    notes = []
    for f in fits.values():
        if not f.fitted:
            notes.append(f"{f.law}: not fitted ({f.message})")
        elif f.message:
            notes.append(f"{f.law}: {f.message}")
    if speeds.max() > 5:
        notes.append(
            f"speeds up to {speeds.max():.3g} m/s: unusually fast; speed_m_s must be in m/s"
        )
    bf = fits[best]
    if best == "linear" and bf.params["mu0"] + bf.params["slope_s_per_m"] * speeds.max() < 0:
        notes.append(
            "the linear law goes below zero within the data; the simulator clips it at zero"
        )
    return FrictionFit(v, m, speeds, means, stds, counts, fits, best, law is not None, tuple(notes))


# =========================================================================== orchestration
@dataclass(frozen=True)
class CharacterizeResult:
    """What a ``characterize_*`` call wrote, and the numbers behind it."""

    kind: str
    name: str
    fit: Any
    document: dict[str, Any]
    yaml_path: Path
    figure_path: Path
    json_path: Path
    summary: tuple[str, ...]

    def report(self) -> str:
        lines = list(self.summary)
        notes = getattr(self.fit, "notes", ())
        lines += [f"  note: {n}" for n in notes]
        model = "material" if self.kind in ("stiffness", "damping") else "substrate"
        lines.append(
            f"wrote {self.yaml_path} ({model}), {self.figure_path.name}, {self.json_path.name} in "
            f"{self.yaml_path.parent}"
        )
        return "\n".join(lines)


_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


def _output_name(name: str | None, data_path: Path) -> str:
    """``--name``, or the data file stem made safe (other characters become ``_``)."""
    if name is None:
        name = re.sub(r"[^A-Za-z0-9_.+-]", "_", data_path.stem).lstrip("._+-")[:100] or "fitted"
    if not _NAME.match(name) or len(name) > 100:
        raise DataError(
            f"--name {name!r}: use letters, digits and _ . + - (it becomes the file name "
            "<name>.yaml)"
        )
    return name


def _out_dir(out_dir: str | Path | None, kind: str, data_path: Path) -> Path:
    return (
        Path(out_dir)
        if out_dir is not None
        else Path("results") / "characterize" / f"{kind}-{data_path.stem}"
    )


def _provenance(
    data: BenchData, command: str, stats: dict[str, float], note: str = ""
) -> dict[str, Any]:
    return {
        "source": "fitted",
        "note": note,
        "data_file": data.path.as_posix(),
        "data_sha256": data.sha256,
        "created_by": command,
        "fit_statistics": {k: float(v) for k, v in stats.items() if math.isfinite(v)},
    }


def _validated(model: type, doc: dict[str, Any], what: str) -> Any:
    from undulate.config import validate

    try:
        return validate(model, doc, source=f"(fitted {what})")
    except ConfigError as exc:
        raise DataError(f"the fitted values do not make a valid {what}: {exc}") from None


def _command(kind: str, data_path: Path, options: Sequence[tuple[str, Any]]) -> str:
    parts = ["undulate characterize", kind, data_path.as_posix()]
    parts += [f"{opt} {val}" for opt, val in options if val is not None]
    return " ".join(parts)


def _load_material(ref: str | Path) -> Any:
    from undulate.config import Material, resolve_reference, validate

    try:
        doc = resolve_reference("materials", str(ref), None)
    except ValueError as exc:
        raise ConfigError(f"--into: {exc}") from None
    return validate(Material, doc, source=f"(--into {ref})")


def _load_substrate(ref: str | Path) -> Any:
    from undulate.config import Substrate, resolve_reference, validate

    try:
        doc = resolve_reference("substrates", str(ref), None)
    except ValueError as exc:
        raise ConfigError(f"--base: {exc}") from None
    return validate(Substrate, doc, source=f"(--base {ref})")


def _run_record() -> dict[str, Any]:
    """Versions, git commit and time of this fit, for ``fit.json``."""
    from undulate.provenance import dependency_versions, git_commit, now_iso

    return {"versions": dependency_versions(), "git_commit": git_commit(), "created": now_iso()}


def characterize_stiffness(
    *,
    data_path: str | Path,
    length_m: float,
    damping_N_m_s_per_rad: float = 0.0,
    name: str | None = None,
    out_dir: str | Path | None = None,
) -> CharacterizeResult:
    """Cantilever data -> material YAML, ``stiffness.png`` and ``fit.json`` in ``out_dir``."""
    from undulate.config import Material
    from undulate.plots.characterize import plot_stiffness
    from undulate.storage import write_json, write_yaml

    data_path = Path(data_path)
    name = _output_name(name, data_path)
    length_m = _positive_option("--length", length_m)
    if not (math.isfinite(damping_N_m_s_per_rad) and damping_N_m_s_per_rad >= 0):
        raise DataError(
            f"--damping must be a non-negative finite number (got {damping_N_m_s_per_rad})"
        )
    data = read_bench_csv(data_path, "stiffness")
    cols = data.columns
    fit = fit_stiffness(
        cols["force_N"],
        cols["deflection_m"],
        length_m=length_m,
        specimen=cols.get("specimen"),
        lines=data.lines,
    )
    damping_given = damping_N_m_s_per_rad > 0
    command = _command(
        "stiffness",
        data_path,
        [
            ("--length", length_m),
            ("--damping", damping_N_m_s_per_rad if damping_given else None),
            ("--name", name),
        ],
    )
    stats = {"r2": fit.r2, "n_points": float(fit.n_points)}
    doc = {
        "name": name,
        "label": None,
        "stiffness_N_m_per_rad": _sig(fit.stiffness_N_m_per_rad),
        "stiffness_source": "fitted",
        "damping_N_m_s_per_rad": float(damping_N_m_s_per_rad),
        "damping_source": "measured" if damping_given else "estimated",
        "uncertainty": {"stiffness_N_m_per_rad": _sig(fit.stiffness_se_N_m_per_rad, 3)},
        "provenance": _provenance(
            data,
            command,
            stats,
            note=f"cantilever test, l = {fit.length_m:g} m, k = F l^2 / (3 v(l)) fitted through "
            "the origin",
        ),
    }
    _validated(Material, doc, "material")
    out = _out_dir(out_dir, "stiffness", data_path)
    damping_line = (
        f"damping_N_m_s_per_rad = {damping_N_m_s_per_rad:g} given with --damping"
        if damping_given
        else "damping_N_m_s_per_rad = 0.0 is the default of --damping: NOT measured; "
        "run `undulate characterize damping ... --into` this file to measure it"
    )
    header = (
        f"Joint material '{name}' fitted by `undulate characterize stiffness` from "
        f"{data.path.as_posix()}.\n"
        f"k = {_pm(fit.stiffness_N_m_per_rad, fit.stiffness_se_N_m_per_rad)} N m/rad (R^2 = "
        f"{fit.r2:.4f}, "
        f"{fit.n_points} points).\n{damping_line}"
    )
    yaml_path = write_yaml(out / f"{name}.yaml", doc, header=header)
    figure = plot_stiffness(
        out / "stiffness.png",
        deflection_m=cols["deflection_m"],
        force_N=cols["force_N"],
        specimen=cols.get("specimen"),
        slope_N_per_m=fit.slope_N_per_m,
        specimen_slopes={
            s.specimen: s.stiffness_N_m_per_rad * 3 / fit.length_m**2 for s in fit.specimens
        },
        label=f"fit: k = {_pm(fit.stiffness_N_m_per_rad, fit.stiffness_se_N_m_per_rad)} N m/rad, "
        f"R² = {fit.r2:.4f}",
        title=f"Cantilever test: {name} (l = {1000 * fit.length_m:g} mm)",
    )
    json_path = write_json(
        out / "fit.json",
        {
            "kind": "stiffness",
            "data_file": data.path.as_posix(),
            "data_sha256": data.sha256,
            "created_by": command,
            **_run_record(),
            **fit.to_dict(),
        },
    )
    summary = [
        f"stiffness of '{name}' from {data.path.as_posix()} ({fit.n_points} points"
        + (f", {len(fit.specimens)} specimens)" if fit.specimens else ")"),
        (
            f"  k = {_pm(fit.stiffness_N_m_per_rad, fit.stiffness_se_N_m_per_rad)} N m/rad   "
            f"R^2 = {fit.r2:.4f}   (l = {fit.length_m:g} m)"
        ),
    ]
    if fit.specimens:
        summary.append(
            "  per specimen: "
            + ", ".join(
                f"{s.specimen} {_pm(s.stiffness_N_m_per_rad, s.stiffness_se_N_m_per_rad)}"
                for s in fit.specimens
            )
        )
    summary.append(f"  {damping_line}")
    return CharacterizeResult(
        "stiffness", name, fit, doc, yaml_path, figure, json_path, tuple(summary)
    )


def characterize_damping(
    *,
    data_path: str | Path,
    mass_kg: float,
    length_m: float,
    stiffness_N_m_per_rad: float | None = None,
    into: str | Path | None = None,
    cycles: int | None = None,
    name: str | None = None,
    out_dir: str | Path | None = None,
) -> CharacterizeResult:
    """Free-decay trace -> material YAML, ``damping.png`` and ``fit.json`` in ``out_dir``.

    ``into`` (a shipped material name or a path) is the material whose damping is replaced;
    its other fields are kept and its stiffness is used when ``stiffness_N_m_per_rad`` is not
    given. The input file is never modified: the updated material goes to ``out_dir``.
    """
    from undulate.config import Material
    from undulate.plots.characterize import plot_damping
    from undulate.storage import write_json, write_yaml

    data_path = Path(data_path)
    mass_kg = _positive_option("--mass", mass_kg)
    length_m = _positive_option("--length", length_m)
    if stiffness_N_m_per_rad is not None:
        stiffness_N_m_per_rad = _positive_option("--stiffness", stiffness_N_m_per_rad)
    base = _load_material(into) if into is not None else None
    if stiffness_N_m_per_rad is None:
        if base is None:
            raise DataError(
                "give the specimen stiffness with --stiffness K, or a material with --into"
            )
        stiffness_N_m_per_rad = base.stiffness_N_m_per_rad
    elif base is not None and not math.isclose(
        stiffness_N_m_per_rad, base.stiffness_N_m_per_rad, rel_tol=1e-6
    ):
        raise DataError(
            f"--stiffness {stiffness_N_m_per_rad:g} differs from the stiffness of {into} "
            f"({base.stiffness_N_m_per_rad:g} N m/rad); omit --stiffness to use the material's "
            "value"
        )
    name = _output_name(name if name is not None or base is None else base.name, data_path)
    data = read_bench_csv(data_path, "damping")
    column = "displacement_m" if "displacement_m" in data.columns else "angle_rad"
    fit = fit_damping(
        data.columns["time_s"],
        data.columns[column],
        stiffness_N_m_per_rad=stiffness_N_m_per_rad,
        mass_kg=mass_kg,
        length_m=length_m,
        cycles=cycles,
        signal_column=column,
    )
    command = _command(
        "damping",
        data_path,
        [
            ("--stiffness", stiffness_N_m_per_rad if into is None else None),
            ("--mass", mass_kg),
            ("--length", length_m),
            ("--into", into),
            ("--cycles", cycles),
            ("--name", name),
        ],
    )
    stats = {
        "log_decrement": fit.log_decrement,
        "log_decrement_fit": fit.log_decrement_fit,
        "damping_ratio": fit.damping_ratio,
        "r2_log_fit": fit.log_fit_r2,
        "cycles": float(fit.cycles),
        "damped_frequency_hz": fit.damped_frequency_hz,
    }
    note = (
        f"free decay over {fit.cycles} cycles; b = 2 zeta sqrt(k I), I = m l^2/3 "
        f"(m = {fit.mass_kg:g} kg, l = {fit.length_m:g} m, k = {fit.stiffness_N_m_per_rad:g} N "
        "m/rad)"
    )
    uncertainty = {"damping_N_m_s_per_rad": _sig(fit.damping_se_N_m_s_per_rad, 3)}
    if base is not None:
        doc = base.model_dump(mode="json")
        old = base.provenance
        note += f"; other fields from {into}" + (
            f" (stiffness data {old.data_file}, sha256 {old.data_sha256})" if old.data_file else ""
        )
        uncertainty = {**(base.uncertainty or {}), **uncertainty}
        doc.update(
            name=name,
            damping_N_m_s_per_rad=_sig(fit.damping_N_m_s_per_rad),
            damping_source="fitted",
        )
    else:
        doc = {
            "name": name,
            "label": None,
            "stiffness_N_m_per_rad": float(stiffness_N_m_per_rad),
            "stiffness_source": "measured",
            "damping_N_m_s_per_rad": _sig(fit.damping_N_m_s_per_rad),
            "damping_source": "fitted",
        }
    doc["uncertainty"] = uncertainty
    doc["provenance"] = _provenance(data, command, stats, note=note)
    _validated(Material, doc, "material")
    out = _out_dir(out_dir, "damping", data_path)
    header = (
        f"Joint material '{name}': damping fitted by `undulate characterize damping` from "
        f"{data.path.as_posix()}.\nb = "
        f"{_pm(fit.damping_N_m_s_per_rad, fit.damping_se_N_m_s_per_rad)} N m s/rad "
        f"(zeta = {_pm(fit.damping_ratio, fit.damping_ratio_se)}, {fit.cycles} cycles)."
        + (
            f"\nOther fields from {into}."
            if base is not None
            else "\nstiffness_N_m_per_rad as given with --stiffness."
        )
    )
    yaml_path = write_yaml(out / f"{name}.yaml", doc, header=header)
    figure = plot_damping(
        out / "damping.png",
        time_s=data.columns["time_s"],
        signal=data.columns[column] - fit.offset,
        signal_column=column,
        peak_times_s=fit.peak_times_s,
        peak_values=fit.peak_values,
        trough_times_s=fit.trough_times_s,
        trough_values=fit.trough_values,
        amplitudes=fit.amplitudes,
        log_fit_intercept=fit.log_fit_intercept,
        log_fit_slope=-fit.log_decrement_fit,
        log_decrement=fit.log_decrement,
        title=f"Free decay: {name}  (zeta = {_pm(fit.damping_ratio, fit.damping_ratio_se)}, "
        f"f_d = {fit.damped_frequency_hz:.4g} Hz)",
    )
    json_path = write_json(
        out / "fit.json",
        {
            "kind": "damping",
            "data_file": data.path.as_posix(),
            "data_sha256": data.sha256,
            "created_by": command,
            **_run_record(),
            **fit.to_dict(),
        },
    )
    summary = (
        f"damping of '{name}' from {data.path.as_posix()} ({fit.cycles} cycles, {column})",
        (
            f"  log decrement = {_pm(fit.log_decrement, fit.log_decrement_se)} (log-amplitude "
            f"fit: {_pm(fit.log_decrement_fit, fit.log_decrement_fit_se)}, "
            f"R^2 = {fit.log_fit_r2:.4f})"
        ),
        (
            f"  zeta = {_pm(fit.damping_ratio, fit.damping_ratio_se)}   "
            f"b = {_pm(fit.damping_N_m_s_per_rad, fit.damping_se_N_m_s_per_rad)} N m s/rad   "
            f"(I = {fit.inertia_kg_m2:.3g} kg m^2)"
        ),
        (
            f"  damped frequency {fit.damped_frequency_hz:.4g} Hz "
            f"({fit.damped_omega_rad_s:.4g} rad/s); sqrt(k/I) = {fit.model_omega_rad_s:.4g} rad/s"
        ),
    )
    return CharacterizeResult("damping", name, fit, doc, yaml_path, figure, json_path, summary)


def characterize_friction(
    *,
    data_path: str | Path,
    direction: str,
    base: str | Path = "cardboard",
    law: str | None = None,
    name: str | None = None,
    out_dir: str | Path | None = None,
) -> CharacterizeResult:
    """Pulling tests -> substrate YAML, ``friction.png`` and ``fit.json`` in ``out_dir``.

    The fitted law replaces ``direction`` of the ``base`` substrate (a shipped name or a path);
    the other direction, ``eps`` and the description's context are kept.
    """
    from undulate.config import Substrate
    from undulate.plots.characterize import plot_friction
    from undulate.storage import write_json, write_yaml

    if direction not in DIRECTIONS:
        raise DataError(f"--direction {direction!r}: allowed: normal, tangential")
    if law is not None and law not in LAWS:
        raise DataError(f"--law {law!r}: allowed: {', '.join(LAWS)}")
    data_path = Path(data_path)
    name = _output_name(name, data_path)
    base_sub = _load_substrate(base)
    data = read_bench_csv(data_path, "friction")
    mu = friction_samples(data)
    fit = fit_friction(data.columns["speed_m_s"], mu, law=law)
    best = fit.best_fit
    other = "tangential" if direction == "normal" else "normal"
    command = _command(
        "friction",
        data_path,
        [("--direction", direction), ("--base", base), ("--law", law), ("--name", name)],
    )
    law_doc: dict[str, Any] = {
        "law": best.law,
        **{k: _sig(v) for k, v in best.params.items()},
        "source": "fitted",
        "uncertainty": {k: _sig(v, 3) for k, v in best.se.items()},
    }
    doc = base_sub.model_dump(mode="json")
    old = base_sub.provenance
    note = (
        f"{direction} friction fitted ({best.law}, {fit.speeds_m_s.size} speeds); "
        f"{other} friction and eps from base substrate '{base_sub.name}' ({base})"
    )
    if old.data_file:
        note += f", which was fitted from {old.data_file} (sha256 {old.data_sha256})"
    doc.update(
        name=name,
        description=f"{direction.capitalize()} friction fitted from {data.path.name}; {other} "
        f"from '{base_sub.name}'.",
    )
    doc[direction] = law_doc
    doc["provenance"] = _provenance(data, command, {"r2": best.r2, "aic": best.aic}, note=note)
    substrate = _validated(Substrate, doc, "substrate")
    notes = list(fit.notes)
    v_mid = float(np.median(fit.speeds_m_s))
    mu_n = _law_value(substrate.normal, v_mid)
    mu_t = _law_value(substrate.tangential, v_mid)
    if mu_n is not None and mu_t is not None and not mu_n > mu_t:
        notes.append(
            f"mu_n ({mu_n:.3g}) <= mu_t ({mu_t:.3g}) at {v_mid:g} m/s: this substrate cannot "
            "propel the body"
        )
    fit = replace(fit, notes=tuple(notes))
    out = _out_dir(out_dir, "friction", data_path)
    header = (
        f"Substrate '{name}': {direction} friction fitted by `undulate characterize friction` from "
        f"{data.path.as_posix()}\n(law {best.law}, R^2 = {best.r2:.4f}, AIC = {best.aic:.2f}); "
        f"{other} friction and eps from '{base_sub.name}'."
    )
    yaml_path = write_yaml(out / f"{name}.yaml", doc, header=header)
    grid = np.linspace(0.0, float(fit.speeds_m_s.max()) * 1.05, 200)
    curves = [
        (
            f"{f.law} (AIC {f.aic:.1f}, R² {f.r2:.3f})"
            if math.isfinite(f.r2)
            else f"{f.law} (AIC {f.aic:.1f})",
            grid,
            law_mu(f.law, f.params, grid),
            f.law == fit.best,
        )
        for f in fit.laws.values()
        if f.fitted
    ]
    figure = plot_friction(
        out / "friction.png",
        speed_m_s=fit.speed_m_s,
        mu=fit.mu,
        speeds_m_s=fit.speeds_m_s,
        mu_mean=fit.mu_mean,
        mu_std=fit.mu_std,
        curves=curves,
        ylabel=f"{direction} friction coefficient μ_{direction[0]} [-]",
        title=f"{direction.capitalize()} friction: {name}",
    )
    json_path = write_json(
        out / "fit.json",
        {
            "kind": "friction",
            "direction": direction,
            "data_file": data.path.as_posix(),
            "data_sha256": data.sha256,
            "created_by": command,
            **_run_record(),
            **fit.to_dict(),
        },
    )
    summary = [
        (
            f"{direction} friction of '{name}' from {data.path.as_posix()} "
            f"({fit.mu.size} samples at {fit.speeds_m_s.size} speeds)"
        )
    ]
    for f in fit.laws.values():
        mark = "*" if f.law == fit.best else " "
        if f.fitted:
            params = ", ".join(f"{k} = {_pm(v, f.se[k])}" for k, v in f.params.items())
            summary.append(f" {mark} {f.law:<12} {params}   R^2 = {f.r2:.4f}   AIC = {f.aic:.2f}")
        else:
            summary.append(f"   {f.law:<12} not fitted: {f.message}")
    summary.append(
        f"  chosen: {fit.best} ({'forced with --law' if fit.forced else 'lowest AIC'}); "
        f"{other} friction from '{base_sub.name}'"
    )
    return CharacterizeResult(
        "friction", name, fit, doc, yaml_path, figure, json_path, tuple(summary)
    )


def _law_value(law: Any, speed: float) -> float | None:
    kind = getattr(law, "law", None)
    if kind in PARAMETERS:
        return float(
            law_mu(kind, {k: getattr(law, k) for k in PARAMETERS[kind]}, np.array([speed]))[0]
        )
    return None
