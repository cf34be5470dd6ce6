#!/usr/bin/env python3
"""The shape of the stress-strain curve around the paper's inflexion point, read from a run.

    python3 docs/paper-2000/inflexion/semilog.py docs/paper-2000/run > docs/paper-2000/inflexion/semilog.md

The paper (section 5.4) says the DEM curve "presents an inflexion point" at strain 0.45, where it leaves
the experiment's and after which "the oedometric modulus rises (sigma_a rises up faster)"; up to there an
exponential law describes it. The table's row (examples/paper_2000.rs) takes the strain where the slope
of log10(stress) is smallest. This script shows the curve that number comes from, along the virgin
envelope of RUN/oedometer.csv: per complete 0.02 of strain (from 0.005; a last partial bin is left
out) the mean stress, b, the slope of the bin means of log10(stress) from the bin before, and the
oedometric modulus d(stress)/d(strain) from the bin before, each bin placed at its rows' mean strain;
then a least-squares slope of log10(stress) against strain over each of the table's three phases
(phase I ends at the first b >= 0.05, phase III starts at the first b >= 0.8; the phase a run is still
in is marked "so far" while RUN/summary.json says the run was interrupted), which says whether the
stress rises faster past b = 0.8 than along phase II, as the paper's does past 0.45. The slopes here
are neither smoothed nor placed between bins, as the table's are, so their smallest need not fall at
the table's inflexion."""
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from oedometer_rows import all_rows, mean, virgin_envelope  # noqa: E402

BIN = 0.02
# Phase I's first rows carry the plate's first contacts (stress of a few kPa); the table's inflexion
# also starts there.
FIRST_STRAIN = 0.005
PHASE_I_END_B = 0.05
PHASE_III_START_B = 0.8


def log_stress(r):
    return math.log10(max(r["stress_top_pa"], 1.0))


def log_slope(rows):
    """Least-squares slope of log10(stress) against strain over `rows` (at least two)."""
    xs = [r["strain_axial"] for r in rows]
    ys = [log_stress(r) for r in rows]
    mx, my = mean(xs), mean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def first_strain(rows, b):
    hit = next((r for r in rows if r["breakage_ratio"] >= b), None)
    return hit["strain_axial"] if hit else None


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: semilog.py RUN")
    run = sys.argv[1]
    rows = [r for r in virgin_envelope(all_rows(run)) if r["strain_axial"] >= FIRST_STRAIN]
    if not rows:
        sys.exit(f"semilog.py: {run} has no loading row at strain >= {FIRST_STRAIN} yet")
    last = rows[-1]["strain_axial"]
    # A run stopped with a checkpoint (interrupted) can still extend its last phase; a finished one cannot.
    with open(os.path.join(run, "summary.json")) as f:
        in_progress = json.load(f)["interrupted"]
    print(f"# The stress-strain curve around its inflexion ({run})\n")
    print(f"Written by semilog.py, virgin envelope to strain {last:.4f} (step {rows[-1]['step']:.0f}). "
          "Slopes and moduli are taken from the bin before.\n")
    print("| strain (bin mean) | stress, kPa (bin mean) | b | d log10(stress) / d strain | "
          "d stress / d strain, MPa |")
    print("|---|---|---|---|---|")
    prev = None
    k = 0
    while (k + 1) * BIN <= last:
        inside = [r for r in rows if k * BIN <= r["strain_axial"] < (k + 1) * BIN]
        k += 1
        if not inside:
            continue
        centre, stress, b = (
            mean([r[key] for r in inside]) for key in ("strain_axial", "stress_top_pa", "breakage_ratio")
        )
        logs = mean([log_stress(r) for r in inside])
        if prev is None:
            slope = modulus = "–"
        else:
            slope = f"{(logs - prev[1]) / (centre - prev[0]):.2f}"
            modulus = f"{(stress - prev[2]) / (centre - prev[0]) / 1e6:.2f}"
        print(f"| {centre:.3f} | {stress / 1e3:.0f} | {b:.3f} | {slope} | {modulus} |")
        prev = (centre, logs, stress)
    end_i = first_strain(rows, PHASE_I_END_B)
    start_iii = first_strain(rows, PHASE_III_START_B)
    print("\n| phase | strains | least-squares d log10(stress) / d strain |")
    print("|---|---|---|")
    # Each phase from its first row to the next phase's first row (excluded); one the run has not
    # left yet ends at its last row.
    for name, lo, hi in [
        (f"I (b < {PHASE_I_END_B})", FIRST_STRAIN, end_i),
        ("II", end_i, start_iii),
        (f"III (b >= {PHASE_III_START_B})", start_iii, None),
    ]:
        if lo is None:
            print(f"| {name} | not reached | – |")
            continue
        inside = [r for r in rows if lo <= r["strain_axial"] and (hi is None or r["strain_axial"] < hi)]
        slope = f"{log_slope(inside):.2f}" if len(inside) > 1 else "–"
        if hi is not None:
            span = f"{lo:.3f} to {hi:.3f}"
        else:
            span = f"{lo:.3f} to {last:.3f}" + (" (so far)" if in_progress else "")
        print(f"| {name} | {span} | {slope} |")


if __name__ == "__main__":
    main()
