"""Compare the tables of two sweep folders, cell for cell, every column but the timings.

For a change that must leave the numbers alone: run the same sweeps before and after it into
two folders and compare them. Columns that only one side has are listed, not compared.

    python benchmarks/compare_tables.py BEFORE_DIR AFTER_DIR

Exit status 0 when every shared column is identical (bit for bit), 1 otherwise.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

TABLES = ("points.parquet", "summary.parquet", "peaks.parquet")


def main() -> int:
    import pandas as pd

    from undulate.sweeps.tables import comparable

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    args = parser.parse_args()
    same = True
    for path in sorted(args.before.rglob("*.parquet")):
        if path.name not in TABLES:
            continue
        other = args.after / path.relative_to(args.before)
        if not other.is_file():
            print(f"{other}: missing")
            same = False
            continue
        a, b = comparable(pd.read_parquet(path)), comparable(pd.read_parquet(other))
        only_a = [c for c in a.columns if c not in b.columns]
        only_b = [c for c in b.columns if c not in a.columns]
        try:
            pd.testing.assert_frame_equal(
                a.drop(columns=only_a), b.drop(columns=only_b), check_exact=True
            )
        except AssertionError as exc:
            print(f"{path.relative_to(args.before)}: differs: {str(exc).splitlines()[0]}")
            same = False
            continue
        extra = f"; only before: {only_a}" if only_a else ""
        extra += f"; only after: {only_b}" if only_b else ""
        print(f"{path.relative_to(args.before)}: {len(a)} rows identical{extra}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
