#!/usr/bin/env bash
# Copies what the main job wrote (RUN: a run directory, e.g. one unpacked by
# scripts/paper-2000-state.sh) into docs/paper-2000/run, without the checkpoint and the 5 MB
# link_strengths.csv, draws its figures and writes table.md from those files (with b by both
# definitions, see below), then sets the run beside
# the 200-tube runs of the same recipe (tube-count/2000-vs-200.md, tube-count/fine-windows.md) and
# reads its maximum of e* as a rate of breakage (estar-max/rate.md) and its semi-log curve around the
# inflexion (inflexion/semilog.md); python3, standard library only.
#   docs/paper-2000/update.sh RUN
set -euo pipefail
cd "$(dirname "$0")/../.."
[ $# -eq 1 ] || { echo "usage: $0 RUN" >&2; exit 2; }
run=$1
dest=docs/paper-2000/run
rm -rf "$dest"; mkdir -p "$dest"
for f in oedometer.csv summary.json run.json prediction.csv gsd_*MPa.csv orientation_*MPa.csv; do
  for p in "$run"/$f; do [ -e "$p" ] && cp "$p" "$dest/"; done
done
# b by both definitions (table.md's "opened" rows): the run's own, written by `shellcrush breakage RUN`,
# else the one counted from the main job's packed states (docs/paper-2000/breakage-definitions).
if [ -e "$run/breakage_definitions.json" ]; then
  cp "$run/breakage_definitions.json" "$dest/"
else
  cp docs/paper-2000/breakage-definitions/breakage_definitions.json "$dest/"
fi
cargo run --quiet --release -- plot "$dest"
cargo run --quiet --release --example paper_2000 -- "$dest" docs/paper-2000/table.md
python3 docs/paper-2000/tube-count/compare.py "$dest" docs/paper-2000/sensitivity/base-200 \
  docs/paper-2000/sensitivity/seed-2 > docs/paper-2000/tube-count/2000-vs-200.md
python3 docs/paper-2000/tube-count/fine_windows.py "$dest" docs/paper-2000/sensitivity/base-200 \
  docs/paper-2000/sensitivity/seed-2 > docs/paper-2000/tube-count/fine-windows.md
python3 docs/paper-2000/estar-max/estar_max.py "$dest" > docs/paper-2000/estar-max/rate.md
python3 docs/paper-2000/inflexion/semilog.py "$dest" > docs/paper-2000/inflexion/semilog.md
