#!/usr/bin/env python3
"""The main job (2,000 tubes) against the same recipe on 200 tubes, on the virgin loading both have reached.

    python3 docs/paper-2000/tube-count/compare.py docs/paper-2000/run docs/paper-2000/sensitivity/base-200 \
        docs/paper-2000/sensitivity/seed-2 > docs/paper-2000/tube-count/2000-vs-200.md

Reads each run's oedometer.csv (the virgin envelope: the first loading, then the reload past the
unload's strain) and summary.json; prints markdown tables: the
sample at H0, the state at given strains, mean top stress over strain windows, and the strains where b and
the top stress first reach given values. Only strains the shorter run has reached are compared.

Runs after the second (the same 200-tube recipe on other deposit seeds) are the 200-tube scatter: the
equal-void-ratio table gives their stress too, so a ratio of the first two can be read against it."""
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from oedometer_rows import all_rows, last_row_at, strain_window_mean, virgin_envelope, void_window_means  # noqa: E402


def load(run):
    """The virgin envelope of the run and its summary."""
    return virgin_envelope(all_rows(run)), json.load(open(f"{run}/summary.json"))


def at(rows, strain, key):
    row = last_row_at(rows, strain)
    return row[key] if row else None


def first(rows, key, value):
    return next((r["strain_axial"] for r in rows if r[key] >= value), None)


def fmt(x, spec):
    return "–" if x is None else format(x, spec)


def main(big, small, scatter):
    (rb, sb), (rs, ss) = load(big), load(small)
    others = [(run.rstrip("/").split("/")[-1], load(run)[0]) for run in scatter]
    reach = min(rb[-1]["strain_axial"], rs[-1]["strain_axial"])
    name = lambda s: f"{s['n_tubes']:,} tubes"
    print(f"# {name(sb)} ({big}) against {name(ss)} ({small})\n")
    print(f"Virgin loading (the first loading, then the reload past the unload's strain) to strain {reach:.3f}, the shorter run's reach. Written by compare.py.\n")
    print(f"| at H0 | {name(sb)} | {name(ss)} |\n|---|---|---|")
    for label, key, spec in [
        ("n(H0), 1/m^3", "number_density_per_m3", ",.0f"),
        ("H0, m", "initial_height_m", ".4f"),
        ("e0", "initial_void_ratio", ".4f"),
    ]:
        print(f"| {label} | {fmt(sb[key], spec)} | {fmt(ss[key], spec)} |")
    print()
    print(f"| strain | b ({name(sb)}) | b ({name(ss)}) | e | e | e* | e* | coordination | coordination |")
    print("|---|---|---|---|---|---|---|---|---|")
    for e in [0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]:
        if e > reach:
            break
        cells = []
        for key, spec in [("breakage_ratio", ".3f"), ("void_ratio", ".3f"), ("modified_void_ratio", ".3f"), ("coordination", ".2f")]:
            cells += [fmt(at(rb, e, key), spec), fmt(at(rs, e, key), spec)]
        print(f"| {e} | " + " | ".join(cells) + " |")
    print()
    print(f"| strain window | mean top stress, kPa ({name(sb)}) | ({name(ss)}) | ratio |\n|---|---|---|---|")
    edges = [0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    for a, b in zip(edges, edges[1:]):
        if a >= reach:
            break
        b = min(b, reach)
        mb, ms = strain_window_mean(rb, a, b), strain_window_mean(rs, a, b)
        ratio = mb / ms if mb and ms else None
        print(f"| {a:.2f}-{b:.3f} | {fmt(mb and mb / 1e3, '.0f')} | {fmt(ms and ms / 1e3, '.0f')} | {fmt(ratio, '.2f')} |")
    print()
    print("At equal void ratio (the same density, whatever the H0 each was seated at), over the void ratios both have passed:\n")
    extra = "".join(f" {n}: kPa | ratio |" for n, _ in others)
    print(f"| e window | mean top stress, kPa ({name(sb)}) | ({name(ss)}) | ratio | mean b ({name(sb)}) | ({name(ss)}) |{extra}")
    print("|---" * (6 + 2 * len(others)) + "|")
    low = max(rb[-1]["void_ratio"], rs[-1]["void_ratio"])
    for k in range(16):
        hi, lo = 3.2 - 0.2 * k, max(3.0 - 0.2 * k, low)
        if hi <= low:
            break
        (mb, bb), (ms, bs) = void_window_means(rb, hi, lo), void_window_means(rs, hi, lo)
        if mb is None or ms is None:
            continue
        cells = []
        for _, ro in others:
            mo = void_window_means(ro, hi, lo)[0]
            cells += [fmt(mo and mo / 1e3, ".0f"), fmt(mo and mb / mo, ".2f")]
        extra = "".join(f" {c} |" for c in cells)
        print(f"| {hi:.1f}-{lo:.2f} | {mb / 1e3:.0f} | {ms / 1e3:.0f} | {mb / ms:.2f} | {bb:.2f} | {bs:.2f} |{extra}")
    print()
    print(f"| first reached | strain ({name(sb)}) | strain ({name(ss)}) | shift |\n|---|---|---|---|")
    for label, key, values in [
        ("b", "breakage_ratio", [0.05, 0.1, 0.2, 0.25, 0.3, 0.5, 0.8]),
        ("top stress, Pa", "stress_top_pa", [1e5, 1.4e5, 3e5, 4.2e5, 1e6, 2.8e6, 6.8e6]),
    ]:
        for v in values:
            fb, fs = first(rb, key, v), first(rs, key, v)
            if fb is None and fs is None:
                continue
            shift = fs - fb if fb is not None and fs is not None else None
            print(f"| {label} >= {v:g} | {fmt(fb, '.3f')} | {fmt(fs, '.3f')} | {fmt(shift, '+.3f')} |")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3:])
