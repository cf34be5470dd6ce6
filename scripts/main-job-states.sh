#!/usr/bin/env bash
# Four packed states of the main job (runs/paper-2000), taken from the repository's history into DEST,
# for `shellcrush bench --state` and `--project`: the benchmark's real, dense, half-broken states,
# which synthetic scenes do not show. Nothing is added to the repository; a clone needs its history
# (not a shallow clone).
#
#   scripts/main-job-states.sh DEST
#   shellcrush bench --state DEST/step-946991 --state DEST/step-2311631 --state DEST/step-3256236 \
#       --state DEST/step-3998205 --thread-counts 2 --project runs/paper-2000
#
# Each state is the run directory as packed (checkpoint.cbor.zst, oedometer.csv, deposit/sample.json.zst,
# ...), which `bench --state` reads as it is.
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 DEST" >&2; exit 2; }
dest=$1
repo=$(cd "$(dirname "$0")/.." && pwd)
# commit:step of the states (strain 0.070, 0.300 at the unload, 0.496, 0.687).
for state in 3bbba77:946991 4f19fd7:2311631 7fd4f31:3256236 f46d18b:3998205; do
  commit=${state%%:*}; step=${state##*:}
  git -C "$repo" cat-file -e "$commit^{commit}" 2>/dev/null ||
    { echo "$0: commit $commit is not in this clone's history: fetch the full history (git fetch --unshallow)" >&2; exit 1; }
  out=$dest/step-$step
  rm -rf "$out"; mkdir -p "$out"
  git -C "$repo" archive "$commit" runs/paper-2000 | tar -x -C "$out" --strip-components=2
  echo "$out: state of $commit (step $step)"
done
