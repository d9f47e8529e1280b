"""Take a fixed share of one core for a bounded time: run the test suite on a "slower machine".

CI runs on a machine we do not control, and the full-stack tests fly real processes against the
clock. Running the suite beside this hog shows which of them depend on a spare core:

    python bench/cpu_hog.py --share 0.6 --seconds 1800 & bash .ci/run; kill %1

Busy ``share`` of every 100 ms, asleep the rest; ends by itself after ``--seconds``.
"""

from __future__ import annotations

import argparse
import sys
import time

PERIOD_S = 0.1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--share", type=float, default=0.6, help="fraction of one core to take, 0..1 (default 0.6)")
    ap.add_argument("--seconds", type=float, default=1800.0, help="stop after this long (default 1800)")
    args = ap.parse_args(argv)
    if not 0.0 <= args.share <= 1.0:
        ap.error(f"--share must be in [0, 1], got {args.share:g}")
    if not 0 < args.seconds < 86400:  # bounded: never a hog left running for good (nan, inf refused)
        ap.error(f"--seconds must be in (0, 86400), got {args.seconds:g}")
    end = time.monotonic() + args.seconds
    busy = args.share * PERIOD_S
    while time.monotonic() < end:
        t0 = time.monotonic()
        while time.monotonic() - t0 < busy:
            pass
        time.sleep(max(0.0, PERIOD_S - (time.monotonic() - t0)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
