#!/usr/bin/env python3
"""Where the maximum of e* falls, read as a rate of breakage.

    python3 docs/paper-2000/estar-max/estar_max.py docs/paper-2000/run [FROM TO] \
        > docs/paper-2000/estar-max/rate.md

The paper's Eq. 17, e* = (e - (1-b) E0) / (1 + (1-b) E0), with the natural strain of its Eq. 19 (the solid
volume is constant, so de/d(strain) = -(1 + e) exactly), gives

    d e*/d strain = (1 + e) (E0 db/dstrain - 1 - (1-b) E0) / (1 + (1-b) E0)^2,

so e* rises while the breakage rate db/dstrain exceeds 1 + 1/E0 - b and has its maximum where the rate
falls to it. The script prints, along the virgin envelope of RUN/oedometer.csv (E0 from summary.json's
tube_void_ratio, the basis of the run's e*), the rate of b over a centred 0.02 of strain beside that
threshold, every 0.005 of strain from FROM to TO (default 0.40 to the run's last strain less 0.01)."""
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from oedometer_rows import all_rows, last_row_at, virgin_envelope  # noqa: E402

HALF_WIDTH = 0.01
STEP = 0.005


def main():
    if len(sys.argv) not in (2, 4):
        sys.exit("usage: estar_max.py RUN [FROM TO]")
    run = sys.argv[1]
    rows = virgin_envelope(all_rows(run))
    summary = json.load(open(f"{run}/summary.json"))
    e0_tube = summary["tube_void_ratio"]
    last = rows[-1]["strain_axial"]
    lo, hi = (float(sys.argv[2]), float(sys.argv[3])) if len(sys.argv) == 4 else (0.40, last - HALF_WIDTH)
    if hi + HALF_WIDTH > last:
        sys.exit(f"estar_max.py: TO {hi} needs rows to strain {hi + HALF_WIDTH:.3f}; {run} stops at {last:.4f}")
    peak = summary["max_modified_void_ratio"]
    print(f"# The maximum of e* as a rate of breakage ({run})\n")
    print(f"Written by estar_max.py. E0 = {e0_tube:.4f} (summary.json tube_void_ratio); the run's maximum of e* "
          f"(summary.json): {peak[1]:.4f} at strain {peak[0]:.4f}. e* rises while db/dstrain > 1 + 1/E0 - b.\n")
    print("| strain | b | db/dstrain (over +-0.01) | 1 + 1/E0 - b | e | e* |")
    print("|---|---|---|---|---|---|")
    k = 0
    while lo + k * STEP <= hi + 1e-9:
        s = lo + k * STEP
        a, b, m = (last_row_at(rows, x) for x in (s - HALF_WIDTH, s + HALF_WIDTH, s))
        rate = (b["breakage_ratio"] - a["breakage_ratio"]) / (b["strain_axial"] - a["strain_axial"])
        threshold = 1 + 1 / e0_tube - m["breakage_ratio"]
        print(f"| {s:.3f} | {m['breakage_ratio']:.3f} | {rate:.2f} | {threshold:.2f} | "
              f"{m['void_ratio']:.3f} | {m['modified_void_ratio']:.4f} |")
        k += 1


if __name__ == "__main__":
    main()
