"""What every bench script shares: ``--json PATH`` / ``--quick`` and a machine-readable report.

Figures go under stable names (documented in each script); NaN and infinities become null, so
any JSON reader takes the file. A report also says how it was measured (cores, load, quick).
"""

import json
import math
import os
import sys
import time
from pathlib import Path

CLK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    """CPU seconds (user + system) process ``pid`` has used so far; NaN once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return math.nan
    return (int(fields[11]) + int(fields[12])) / CLK


def add_common_args(parser) -> None:
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON to PATH")
    parser.add_argument("--quick", action="store_true", help="a short smoke run (proves the bench works)")


def check_target(path: str | None) -> None:
    """Refuse an unwritable --json PATH before the (long) run, in one line."""
    if not path:
        return
    parent = Path(path).resolve().parent
    if not parent.is_dir() or Path(path).is_dir() or not os.access(parent, os.W_OK):
        sys.exit(f"{Path(sys.argv[0]).name}: error: --json {path}: cannot write there")


def _clean(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def write_report(path: str | None, bench: str, figures: dict, quick: bool) -> None:
    if not path:
        return
    report = {
        "bench": bench,
        "quick": bool(quick),
        "cores": os.cpu_count(),
        "load_1min": round(os.getloadavg()[0], 2),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **_clean(figures),
    }
    Path(path).write_text(json.dumps(report, indent=2, allow_nan=False) + "\n", encoding="utf-8")
