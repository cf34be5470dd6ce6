"""Rows of an oedometer run's oedometer.csv, shared by the comparison scripts of docs/paper-2000
(tube-count/compare.py, sensitivity/windows.py): which rows are loading, and means over void-ratio
windows."""
import csv

# The loading phases of the paper's programme: the first loading (1) and the reload (3); 2 is the unload.
LOADING_PHASES = (1.0, 3.0)


def loading_rows(run):
    """Every loading row (phases 1 and 3) of `run`/oedometer.csv, as floats."""
    return [r for r in all_rows(run) if r["phase"] in LOADING_PHASES]


def virgin_envelope(rows):
    """The first loading, then the reload's rows past the largest strain before them (an unload-reload
    cycle retraces strains the first loading reached). `rows` are every row of a run, in order."""
    out, reached = [], 0.0
    for r in rows:
        if r["phase"] in LOADING_PHASES and r["strain_axial"] > reached:
            out.append(r)
        reached = max(reached, r["strain_axial"])
    return out


def all_rows(run):
    """Every row of `run`/oedometer.csv, as floats."""
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(f"{run}/oedometer.csv"))]


def last_row_at(rows, strain):
    """The last of `rows` at or below `strain`; None if there is none."""
    below = [r for r in rows if r["strain_axial"] <= strain]
    return below[-1] if below else None


def mean(values):
    return sum(values) / len(values) if values else None


def strain_window_mean(rows, a, b, key="stress_top_pa"):
    """Mean of `key` over the rows with a <= strain < b; None if there are none."""
    return mean([r[key] for r in rows if a <= r["strain_axial"] < b])


def void_window_means(rows, hi, lo):
    """Mean top stress (Pa) and mean b over the rows with lo < e <= hi; None, None if there are none."""
    inside = [r for r in rows if lo < r["void_ratio"] <= hi]
    return mean([r["stress_top_pa"] for r in inside]), mean([r["breakage_ratio"] for r in inside])
