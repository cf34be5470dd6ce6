#!/usr/bin/env python3
"""The sweep's comparison tables: mean top stress per strain window, b at given strains, and the mean
top stress and b per void-ratio window, of the loading rows (phases 1 and 3) of each run's oedometer.csv.

    python3 docs/paper-2000/sensitivity/windows.py docs/paper-2000/sensitivity/base-200 \
        docs/paper-2000/sensitivity/r009-mu-0.1 ...

The first run is the reference of the ratio rows. Comparing at equal void ratio sets aside what a run's
seat changed in H0: two samples seated to different densities are at different e at the same strain.
Prints markdown."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from oedometer_rows import loading_rows, strain_window_mean, void_window_means  # noqa: E402

STRAINS = [(0.01, 0.05), (0.05, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 0.5), (0.5, 0.6), (0.6, 0.7)]
AT = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
VOIDS = [(3.2 - 0.2 * k, 3.0 - 0.2 * k) for k in range(12)]


def kpa(x):
    return "–" if x is None else f"{x / 1e3:,.0f}"


def ratio(x, ref):
    return "–" if x is None or not ref else f"{x / ref:.2f}"


def table(header, labels, runs, cells, ratios=True):
    print(f"| {header} | " + " | ".join(labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    ref = cells(runs[0][1])
    for name, rows in runs:
        values = cells(rows)
        print(f"| {name} | " + " | ".join(v if isinstance(v, str) else kpa(v) for v in values) + " |")
        if ratios and name != runs[0][0]:
            print(f"| ratio {name} / {runs[0][0]} | " + " | ".join(ratio(v, r) for v, r in zip(values, ref)) + " |")
    print()


def main(dirs):
    runs = [(d.rstrip("/").split("/")[-1], loading_rows(d)) for d in dirs]
    print("Mean top stress, kPa, per strain window:\n")
    table("strain", [f"{a:g}-{b:g}" for a, b in STRAINS], runs,
          lambda rows: [strain_window_mean(rows, a, b) for a, b in STRAINS])
    print("b at the strains (the last loading row at or below each):\n")

    def b_at(rows):
        out = []
        for s in AT:
            below = [r for r in rows if r["strain_axial"] <= s]
            out.append(f"{below[-1]['breakage_ratio']:.3f}" if below else "–")
        return out

    table("strain", [f"{s:g}" for s in AT], runs, b_at, ratios=False)
    print("Mean top stress, kPa, and mean b, per void-ratio window (e from high to low):\n")

    def by_void(rows):
        out = []
        for hi, lo in VOIDS:
            s, b = void_window_means(rows, hi, lo)
            out.append("–" if s is None else f"{s / 1e3:,.0f} (b {b:.2f})")
        return out

    table("e", [f"{hi:.1f}-{lo:.1f}" for hi, lo in VOIDS], runs, by_void, ratios=False)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
