"""docs/accuracy.md is not stale: a few of its rows, recomputed, match the stored table.

The rows are recomputed with the code of ``bench/accuracy.py`` (same inputs, seeds,
mpmath references and error measures). A stored max or RMS error matches when it is
within 4 ulp or a factor of 2 of the recomputed one, whichever is looser; the counts of
bad outcomes must be equal. Regenerate the table with ``make accuracy``.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "docs" / "accuracy.md"

#: Rows recomputed here: a defect row, a gimbal-lock row, an ill-conditioned row,
#: a near-pi row and a rigid-transform row (a few seconds together).
SUBSET = [
    "from_quat/scale_1e-310",
    "as_rotvec/near_pi",
    "as_euler_lock/ZXY",
    "rotation_between/near_antiparallel",
    "apply/scale_1e+308",
    "as_exp_coords/small",
]
ERROR_COLUMNS = ["kinemath max", "kinemath RMS", "scipy max", "scipy RMS"]
COUNT_COLUMNS = ["kinemath bad", "scipy bad"]
ULP = 2.0**-52


def _load_accuracy():
    spec = importlib.util.spec_from_file_location("kinemath_bench_accuracy", ROOT / "bench" / "accuracy.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def acc():
    return _load_accuracy()


def _value(cell: str) -> float:
    return math.nan if cell == "-" else float(cell)


def errors_match(stored: str, fresh: str) -> bool:
    """Within 4 ulp or a factor of 2 (the looser); '-' (no finite result) only matches '-'."""
    a, b = _value(stored), _value(fresh)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 4 * ULP or (b / 2 <= a <= 2 * b)


def mismatches(stored: dict, fresh: dict) -> list[str]:
    """Cells of the stored rows that do not match the freshly computed ones."""
    out = []
    for key, new in fresh.items():
        if key not in stored:
            out.append(f"{key}: missing from the table")
            continue
        old = stored[key]
        for col in ERROR_COLUMNS:
            if not errors_match(old[col], new[col]):
                out.append(f"{key}: {col} stored {old[col]}, now {new[col]}")
        for col in COUNT_COLUMNS:
            if old[col] != new[col]:
                out.append(f"{key}: {col} stored {old[col]}, now {new[col]}")
    return out


@pytest.fixture(scope="module")
def stored(acc):
    assert TABLE.exists(), "docs/accuracy.md is missing: run `make accuracy`"
    return acc.parse_table(TABLE.read_text())


@pytest.fixture(scope="module")
def fresh(acc):
    results = acc.compute(SUBSET)
    return acc.parse_table(acc.render(results))


def test_recomputed_rows_match_the_table(stored, fresh):
    assert sorted(fresh) == sorted(SUBSET)
    bad = mismatches(stored, fresh)
    assert not bad, "docs/accuracy.md is stale (run `make accuracy`):\n" + "\n".join(bad)


def test_table_has_every_row_of_the_script(acc, stored):
    assert sorted(stored) == sorted(r.key for r in acc.ROWS)


def test_an_edited_number_is_detected(stored, fresh):
    key = SUBSET[1]
    edited = {k: dict(v) for k, v in stored.items()}
    edited[key]["kinemath max"] = f"{3 * float(fresh[key]['kinemath max']) + 1e-14:.2e}"
    assert mismatches(edited, fresh) == [
        f"{key}: kinemath max stored {edited[key]['kinemath max']}, now {fresh[key]['kinemath max']}"]
    edited = {k: dict(v) for k, v in stored.items()}
    edited[key]["scipy bad"] = "7"
    assert any("scipy bad" in m for m in mismatches(edited, fresh))


def test_error_tolerance():
    assert errors_match("1.00e-16", "8.00e-16")  # within 4 ulp
    assert errors_match("1.00e-10", "1.90e-10")  # within a factor of 2
    assert not errors_match("1.00e-10", "2.50e-10")
    assert not errors_match("1.00e-15", "3.00e-15")
    assert errors_match("-", "-")
    assert not errors_match("-", "1.00e-16")
