"""Checks the README's results table against fresh runs.

Runs, in-process, the commands the table names: ``grinding compare
grinding/scenarios/paper.yaml`` (smooth and direct switching on the flat wall) and
``grinding run grinding/scenarios/{tilted_wall,curved_wall}.yaml --no-reference``, into
``--out`` (default ``out/readme``), reads their ``metrics.json`` and compares every number
of the table's columns with the fresh value. Tolerance: one unit of the last digit the
README prints (``0.55`` within 0.01, ``91`` within 1): the table is rounded, and a change
beyond its rounding is a change of the result. Prints every cell; exits 1 if one differs.

Run: .venv/bin/python scripts/check_readme.py [--out DIR] [--reuse]
(``--reuse``: read the metrics.json files a previous run left in DIR; ~4 min on 2 cores
otherwise.)
"""

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SCENARIOS = ROOT / "grinding" / "scenarios"
ROWS = {
    # README row label: metrics.json key(s), "a / b" cells in that order
    "t_contact (s)": ("t_contact_s",),
    "impact overshoot (N)": ("impact_force_overshoot_N",),
    "peak normal force (N)": ("peak_normal_force_N",),
    "force error max / rms (N)": ("force_error_max_N", "force_error_rms_N"),
    "position error free / contact (mm)": ("position_error_free_max_mm",
                                           "position_error_contact_max_mm"),
    "centre of pressure offset (mm)": ("cop_offset_max_mm",),
    "tool tilt (deg)": ("tool_tilt_error_max_deg",),
}
COLUMNS = {
    # README column: (command's metrics.json under --out, key in it or None)
    "smooth, flat": ("paper/metrics.json", "smooth"),
    "direct, flat": ("paper/metrics.json", "direct"),
    "smooth, 10 deg": ("tilted_wall/metrics.json", None),
    "smooth, 1 m column": ("curved_wall/metrics.json", None),
}


def readme_table(path=README) -> dict:
    """The results table: {row label: {column: cell text}} (the first table whose header
    names the COLUMNS)."""
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and set(COLUMNS) <= set(cells):
            header = cells
            table = {}
            for row in lines[i + 2:]:
                if not row.startswith("|"):
                    break
                values = [c.strip() for c in row.strip().strip("|").split("|")]
                table[values[0]] = dict(zip(header[1:], values[1:]))
            return table
    raise LookupError(f"no results table with the columns {list(COLUMNS)} in {path}")


def tolerance(text: str) -> float:
    """One unit of the last digit printed in ``text`` ("0.55" -> 0.01, "91" -> 1)."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 10.0 ** -decimals


def compare_cell(text: str, keys, metrics: dict) -> list:
    """[(key, README value, fresh value, within tolerance)] for one cell."""
    parts = [p.strip() for p in text.split("/")]
    if len(parts) != len(keys):
        raise ValueError(f"cell {text!r}: expected {len(keys)} numbers ({' / '.join(keys)})")
    out = []
    for part, key in zip(parts, keys):
        if not re.fullmatch(r"-?\d+(\.\d+)?", part):
            raise ValueError(f"cell {text!r}: {part!r} is not a number")
        fresh = metrics[key]
        out.append((key, float(part), fresh,
                    fresh is not None and abs(float(part) - fresh) <= tolerance(part) + 1e-12))
    return out


def check(table: dict, metrics_by_column: dict, rows=ROWS) -> list:
    """Every compared cell: (row, column, key, README value, fresh value, ok)."""
    results = []
    for row, keys in rows.items():
        if row not in table:
            raise LookupError(f"the README's results table has no row {row!r}")
        for column, metrics in metrics_by_column.items():
            for key, said, fresh, ok in compare_cell(table[row][column], keys, metrics):
                results.append((row, column, key, said, fresh, ok))
    return results


def fresh_metrics(out: Path, reuse: bool) -> dict:
    """{column: metrics} from the commands the README names (run unless ``reuse``)."""
    from grinding.cli import main

    commands = {
        "paper": ["compare", str(SCENARIOS / "paper.yaml"), "--out", str(out / "paper")],
        "tilted_wall": ["run", str(SCENARIOS / "tilted_wall.yaml"), "--no-reference",
                        "--out", str(out / "tilted_wall")],
        "curved_wall": ["run", str(SCENARIOS / "curved_wall.yaml"), "--no-reference",
                        "--out", str(out / "curved_wall")],
    }
    for name, argv in commands.items():
        if not (reuse and (out / name / "metrics.json").is_file()):
            print("grinding " + " ".join(argv), flush=True)
            if main(argv) != 0:
                raise SystemExit(f"grinding {' '.join(argv)} failed")
    metrics = {}
    for column, (file, key) in COLUMNS.items():
        data = json.loads((out / file).read_text())
        metrics[column] = data[key] if key else data
    return metrics


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "readme")
    parser.add_argument("--reuse", action="store_true",
                        help="read the metrics.json files already in --out")
    args = parser.parse_args(argv)
    results = check(readme_table(), fresh_metrics(args.out, args.reuse))
    for row, column, key, said, fresh, ok in results:
        print(f"{'ok  ' if ok else 'DIFF'} {row:36s} {column:20s} {key:32s} "
              f"README {said:8g}  fresh {fresh if fresh is None else round(fresh, 4)}")
    bad = [r for r in results if not r[-1]]
    print(f"{len(results) - len(bad)} of {len(results)} numbers as in the README")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
