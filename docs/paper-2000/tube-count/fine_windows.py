#!/usr/bin/env python3
"""Mean top stress (kPa) and mean b per narrow window of void ratio, for several runs side by side.

    python3 docs/paper-2000/tube-count/fine_windows.py docs/paper-2000/run \
        docs/paper-2000/sensitivity/base-200 docs/paper-2000/sensitivity/seed-2

The narrow windows (0.06 to 0.07 of e) around the maximum of e* show how smooth each run's stress is in
e: compare.py's 0.2-wide windows average over the stress drops of a 200-tube run."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from oedometer_rows import all_rows, virgin_envelope, void_window_means  # noqa: E402

WINDOWS = [(1.40, 1.33), (1.33, 1.27), (1.27, 1.20), (1.20, 1.14), (1.14, 1.08)]

if len(sys.argv) < 2:
    sys.exit("usage: fine_windows.py RUN [RUN...]")
envelopes = [virgin_envelope(all_rows(r)) for r in sys.argv[1:]]
print("| e window | " + " | ".join(f"{r}: kPa | b" for r in sys.argv[1:]) + " |")
print("|---|" + "---|---|" * len(envelopes))
for hi, lo in WINDOWS:
    cells = []
    for rows in envelopes:
        if min(r["void_ratio"] for r in rows) > lo:
            cells += ["–", "–"]  # not passed whole
            continue
        stress, b = void_window_means(rows, hi, lo)
        cells += [f"{stress / 1e3:.0f}", f"{b:.2f}"]
    print(f"| {hi:.2f}-{lo:.2f} | " + " | ".join(cells) + " |")
