#!/usr/bin/env bash
# Outputs of the test configs with two binaries: every file but the wall-time records must match byte for byte.
# usage: scripts/byte-identity.sh BEFORE_BIN AFTER_BIN WORKDIR   (issue 20's check of a refactoring)
# Jobs: urc, shear, deposit-20, an oedometer with seat, load, unload, hold and reload (VTK on), the same
# split at 2,500 steps and resumed, and predict. Checkpoints are compared as files: both binaries must
# write the same checkpoint format.
set -euo pipefail
before=$(realpath "$1"); after=$(realpath "$2"); work=$3; repo=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$work"; mkdir -p "$work"
printf '[urc]\nvtk_every = 4000\n' > "$work/urc.toml"
printf '[shear]\nvtk_every = 4000\n' > "$work/shear.toml"
sed '/^\[deposit\]/a vtk_every = 3000' "$repo/configs/deposit-20.toml" > "$work/dep-vtk.toml"
cat > "$work/oed.toml" <<'T'
[oedometer]
plate_velocity = 0.5
max_plate_velocity = 0.5
output_every = 100
checkpoint_every = 1500
vtk_every = 2000
stress_levels = [0.14e6]
phases = [
  { action = "seat", stress = 2e4 },
  { action = "load", until_strain = 0.03 },
  { action = "unload", until_stress_fraction = 0.5 },
  { action = "hold", stress = 2e4, duration = 0.0005 },
  { action = "load", until_strain = 0.04 },
]
T
for side in before after; do
  bin=${!side}; d="$work/$side"; mkdir -p "$d"
  "$bin" --quiet --threads 2 urc --out "$d/urc"
  "$bin" --quiet --threads 2 shear --out "$d/shear"
  "$bin" --quiet --threads 2 urc "$work/urc.toml" --out "$d/urc-vtk"
  "$bin" --quiet --threads 2 shear "$work/shear.toml" --out "$d/shear-vtk"
  "$bin" --quiet --threads 2 deposit "$repo/configs/deposit-20.toml" --out "$d/dep"
  "$bin" --quiet --threads 2 deposit "$work/dep-vtk.toml" --out "$d/dep-vtk"
  "$bin" --quiet --threads 2 oedometer "$work/oed.toml" --sample "$d/dep/sample.json" --out "$d/oed"
  "$bin" --quiet --threads 2 oedometer "$work/oed.toml" --sample "$d/dep/sample.json" --out "$d/oed-split" --stop-after-steps 2500
  "$bin" --quiet --threads 2 oedometer "$work/oed.toml" --sample "$d/dep/sample.json" --out "$d/oed-split" --resume
  "$bin" --quiet predict --e0 3.0 --out "$d/prediction.csv"
done
cd "$work"
n=0; bad=0
while IFS= read -r f; do
  rel=${f#before/}
  case "$rel" in */run.json|*/summary.json|*/cost.json|*/plots/*) continue;; esac
  n=$((n+1))
  if ! cmp -s "before/$rel" "after/$rel"; then echo "DIFFERS: $rel"; bad=$((bad+1)); fi
done < <(find before -type f | sort)
# summary.json and cost.json: identical once the wall time and stage timings are dropped (a before
# without cost.json is older than it: nothing to compare).
for s in $(cd before && find . -name summary.json -o -name cost.json | sort); do
  n=$((n+1))
  # Keys only the after has (new fields) are not compared.
  if ! python3 -c "
import json,sys
a,b=(json.load(open(f)) for f in sys.argv[1:])
skip={'wall_time_s','stage_ms','time_per_step_us'}
sys.exit(any(a[k]!=b.get(k) for k in a if k not in skip))" "before/$s" "after/$s"; then
    echo "DIFFERS: $s (beyond wall times)"; bad=$((bad+1))
  fi
done
echo "$n files compared, $bad differ"
