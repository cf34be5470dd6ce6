#!/usr/bin/env bash
# Copies one finished run of the sensitivity sweep into docs/paper-2000/sensitivity/NAME (its outputs
# without the checkpoint and link_strengths.csv, the deposit's summary, four figures) and writes
# NAME/table.md beside the paper with the paper_2000 example; then redraws the overlays of
# sensitivity.toml's runs into docs/paper-2000/sensitivity/overlays (not for a run of another sweep,
# such as seed.toml's: pass --no-overlays).
#   docs/paper-2000/sensitivity/collect.sh SWEEP_OUT RUN_ID NAME [--no-overlays]
#   e.g. docs/paper-2000/sensitivity/collect.sh /tmp/s/sens r001-deposit.contact.sector.mu-0.3 r001-deposit-mu-0.3
#        docs/paper-2000/sensitivity/collect.sh /tmp/s/seed r000-base seed-2 --no-overlays
set -euo pipefail
cd "$(dirname "$0")/../../.."
[ $# -eq 3 ] || { [ $# -eq 4 ] && [ "$4" = --no-overlays ]; } ||
  { echo "usage: $0 SWEEP_OUT RUN_ID NAME [--no-overlays]" >&2; exit 2; }
out=$1; run=$1/runs/$2; dest=docs/paper-2000/sensitivity/$3
[ -f "$run/summary.json" ] || { echo "$0: $run has no summary.json: the run is not done" >&2; exit 1; }
rm -rf "$dest"; mkdir -p "$dest/plots"
for f in config.toml run.json summary.json oedometer.csv prediction.csv gsd_*MPa.csv orientation_*MPa.csv; do
  for p in "$run"/$f; do [ -e "$p" ] && cp "$p" "$dest/"; done
done
cp "$run/deposit/summary.json" "$dest/deposit-summary.json"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cp "$dest"/*.csv "$dest"/summary.json "$dest"/run.json "$tmp/"
cargo run --quiet --release -- plot "$tmp"
for f in oedometer_stress_strain oedometer_breakage oedometer_void_ratios grading_2.8MPa; do
  [ -e "$tmp/plots/$f.png" ] && cp "$tmp/plots/$f.png" "$dest/plots/"
done
cargo run --quiet --release --example paper_2000 -- "$dest" "$dest/table.md"
[ $# -eq 4 ] && exit 0
# --summarize fails while runs remain (and says which): the overlays then hold the runs done so far.
cargo run --quiet --release -- batch docs/paper-2000/sensitivity/sensitivity.toml --out "$out" --summarize ||
  echo "$0: overlays drawn from the runs done so far" >&2
mkdir -p docs/paper-2000/sensitivity/overlays
cp "$out"/overlay*.png docs/paper-2000/sensitivity/overlays/
