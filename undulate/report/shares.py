"""``undulate report --robustness DIR``: beside each claim, the share of the plausible
parameters in which it holds, read from a folder of ``undulate robustness``
(:mod:`undulate.report.robustness`, docs/robustness.md).

The folder is read as data and checked before the report writes anything: its manifest says
kind ``robustness`` and ``finished``; ``robustness.json`` is a bounded JSON file whose claim
records each name a claim of the report (same id, study and test), count their samples and
holding samples consistently and carry an interval around the share. Anything else is one
:class:`~undulate.errors.StorageError` (exit 2). The report's claims that the folder does not
judge (not in it, or no sample ran their study) are shown as ``not judged``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from undulate import storage
from undulate.config.loader import read_text
from undulate.errors import StorageError
from undulate.paths import display_path

RESULT = "robustness.json"  # the result file of undulate robustness (report.robustness.RESULT)
MAX_RESULT_BYTES = 16 * 1024 * 1024  # a robustness.json is ~100 KB (claims x parameters)
COLUMN = "holds in X % of the plausible parameters [95 % interval] (n samples; fails, open)"
NOT_JUDGED = "not judged"
MAX_TEXT = 4096  # a path or a design name, shown in the report's header


def read_robustness(folder: str | Path, claims: Sequence[Any]) -> dict[str, Any]:
    """The robustness study of ``folder`` for the report's ``claims`` (the claims file's
    :class:`~undulate.report.spec.Claim` entries).

    Returns ``{"header": {...}, "shares": {claim id: {...}}}``: the header names the folder,
    the priors file, the number of samples (and of frequency samples), the design, the seed
    and the study's notes; each share has ``share_holds``, ``share_low``, ``share_high``,
    ``n_samples`` and ``n_holds`` (and ``n_fails`` where the file has it). A claim of the
    report that the folder does not judge has no entry.
    """
    where = Path(folder)
    shown = f"--robustness {display_path(where)}"
    if not where.is_dir():
        raise StorageError(f"{shown}: not a folder (give the --out folder of undulate robustness)")
    manifest = storage.read_manifest(where)  # a damaged manifest: one line
    if manifest is None or manifest.kind != "robustness":
        found = "has no manifest.json" if manifest is None else f"is a {manifest.kind} folder"
        raise StorageError(f"{shown}: {found}, not a folder written by undulate robustness")
    if manifest.status != "finished":
        raise StorageError(
            f"{shown}: the study is not finished (its manifest says {manifest.status}); "
            "run undulate robustness again to finish it"
        )
    path = where / RESULT
    if not path.is_file():
        raise StorageError(f"{shown} is damaged: it says finished but {RESULT} is missing")
    text = read_text(path, RESULT, max_bytes=MAX_RESULT_BYTES, error=StorageError)
    try:
        doc = json.loads(text)
        if not isinstance(doc, dict):
            raise ValueError("not a JSON object")
        header = _header(doc, where)
        shares = _shares(doc.get("claims"), claims)
    except (ValueError, KeyError, TypeError) as exc:
        raise StorageError(f"{shown}: {RESULT} is not a robustness result ({exc})") from None
    return {"header": header, "shares": shares}


def _count(doc: dict[str, Any], key: str, low: int = 0) -> int:
    value = doc.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{key} must be a whole number of at least {low} (got {value!r})")
    return value


def _text(doc: dict[str, Any], key: str) -> str:
    value = doc.get(key)
    if not isinstance(value, str) or len(value) > MAX_TEXT:
        shown = repr(value) if not isinstance(value, str) else f"{len(value)} characters"
        raise ValueError(f"{key} must be text of at most {MAX_TEXT} characters (got {shown})")
    return value


def _header(doc: dict[str, Any], folder: Path) -> dict[str, Any]:
    notes = doc.get("notes", [])
    if not isinstance(notes, list) or not all(
        isinstance(n, str) and len(n) <= MAX_TEXT for n in notes
    ):
        raise ValueError(f"notes must be a list of texts of at most {MAX_TEXT} characters")
    n_samples = _count(doc, "n_samples", 1)
    n_frequency = _count(doc, "n_frequency_samples")
    if n_frequency > n_samples:
        raise ValueError(f"n_frequency_samples {n_frequency} is above n_samples {n_samples}")
    return {
        "folder": display_path(folder),
        "priors": display_path(_text(doc, "priors")),
        "n_samples": n_samples,
        "n_frequency_samples": n_frequency,
        "design": _text(doc, "design"),
        "seed": _count(doc, "seed"),
        "interval": "Wilson 95 %",
        "notes": list(notes),
    }


def _shares(records: Any, claims: Sequence[Any]) -> dict[str, dict[str, Any]]:
    """The share of each judged claim, every record checked against the report's claims."""
    if not isinstance(records, list) or not records:
        raise ValueError("claims is not a list of claim records, or is empty")
    ours = {c.id: c for c in claims}
    out: dict[str, dict[str, Any]] = {}
    for i, r in enumerate(records):
        if not isinstance(r, dict) or not isinstance(r.get("claim"), str):
            raise ValueError(f"claim record {i} names no claim")
        cid = r["claim"]
        if cid in out:
            raise ValueError(f"claim {cid} is given twice")
        claim = ours.get(cid)
        if claim is None:
            raise ValueError(
                f"claim {cid} is not a claim of this report's claims file; the study judged "
                "other claims (run undulate robustness with the report's manifest)"
            )
        for key in ("study", "test"):
            if r.get(key) != getattr(claim, key):
                raise ValueError(
                    f"claim {cid}: its {key} is {r.get(key)!r} there and {getattr(claim, key)!r} "
                    "in this report's claims file"
                )
        n, k = _count(r, "n_samples"), _count(r, "n_holds")
        if k > n:
            raise ValueError(f"claim {cid}: n_holds {k} is above n_samples {n}")
        if n == 0:
            continue  # no sample ran its study: not judged
        low, high = r.get("share_low"), r.get("share_high")
        share = k / n
        if not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in (low, high)
        ) or not (0.0 <= low <= share <= high <= 1.0):  # type: ignore[operator]
            raise ValueError(
                f"claim {cid}: the interval [{low!r}, {high!r}] does not hold its share "
                f"{k}/{n} within 0 to 1"
            )
        out[cid] = {
            "share_holds": share,
            "share_low": float(low),  # type: ignore[arg-type]
            "share_high": float(high),  # type: ignore[arg-type]
            "n_samples": n,
            "n_holds": k,
        }
        if "n_fails" in r:  # the samples where it fails; the rest are open (inconclusive)
            f = _count(r, "n_fails")
            if k + f > n:
                raise ValueError(f"claim {cid}: n_holds {k} and n_fails {f} exceed n_samples {n}")
            out[cid]["n_fails"] = f
    return out


def share_text(entry: dict[str, Any] | None) -> str:
    """A claim's cell of the robustness column: ``62 % [45, 77] (32 samples; fails in 10,
    open in 2)``, or ``not judged``. Open samples are inconclusive or have no data."""
    if not entry:
        return NOT_JUDGED
    n = entry["n_samples"]
    split = ""
    if "n_fails" in entry:
        split = f"; fails in {entry['n_fails']}, open in {n - entry['n_holds'] - entry['n_fails']}"
    return (
        f"{100 * entry['share_holds']:.0f} % [{100 * entry['share_low']:.0f}, "
        f"{100 * entry['share_high']:.0f}] ({n} samples{split})"
    )


def header_text(header: dict[str, Any]) -> str:
    """One sentence: where the robustness column comes from."""
    freq = (
        f"; {header['n_frequency_samples']} of them for the claims on the frequency studies"
        if header["n_frequency_samples"] < header["n_samples"]
        else ""
    )
    return (
        f"Robustness (column '{COLUMN}'): the share of {header['n_samples']} parameter "
        f"vectors drawn from the priors {header['priors']} ({header['design']} design, seed "
        f"{header['seed']}{freq}) in which the claim holds, with its {header['interval']} "
        f"interval, from undulate robustness in {header['folder']}; '{NOT_JUDGED}': a claim "
        "that study did not judge."
    )
