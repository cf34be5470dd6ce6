#!/usr/bin/env bash
# The main job's run directory kept in the repository (runs/paper-2000), compressed, so that a run split
# into parts (a batch scheduler's time limit, a laptop closed, the next part on another machine) goes on
# exactly where the last part stopped, and so that its final state can be unpacked to draw the figures
# of docs/ again (runs/README.md).
#
#   scripts/paper-2000-state.sh unpack RUN   # runs/paper-2000 -> RUN, then:
#   shellcrush oedometer --out RUN --threads 2 --resume --stop-after-minutes 140
#   scripts/paper-2000-state.sh pack RUN     # RUN -> runs/paper-2000 (replaced whole)
#
# A third argument names another state folder runs/NAME, for the other long runs split into parts (a
# `batch` output directory, say): `pack /tmp/s/sens runs/sensitivity-200`.
#
# Packed: every file of RUN but plots/ and vtk/ folders; files above 1 MB (the sample, link_strengths.csv) go
# through zstd -19 and get a .zst suffix. The checkpoint is already compressed (checkpoint.cbor.zst) and
# is copied as it is. Every oedometer.csv stays plain text at any size, so that git stores each part as
# appended lines.
set -euo pipefail
usage() { echo "usage: $0 pack|unpack RUN [STATE (default runs/paper-2000)]" >&2; exit 2; }
[ $# -eq 2 ] || [ $# -eq 3 ] || usage
cmd=$1; run=$2
repo=$(cd "$(dirname "$0")/.." && pwd); rel=${3:-runs/paper-2000}
# pack replaces STATE whole: only a folder of its own under runs/ may be named.
case "$rel" in
  runs/*/*|*..*|runs/.*) echo "$0: STATE $rel: name a folder runs/NAME (one level, no ..)" >&2; exit 2 ;;
  runs/?*) ;;
  *) echo "$0: STATE $rel: name a folder runs/NAME of the repository" >&2; exit 2 ;;
esac
state=$repo/$rel
command -v zstd >/dev/null || { echo "$0: zstd not found: install it (apt-get install zstd)" >&2; exit 1; }
case "$cmd" in
  pack)
    # A run directory has its checkpoint; a batch directory its batch.json (runs may still be depositing).
    [ -e "$run/batch.json" ] || [ -n "$(find "$run" -name checkpoint.cbor.zst -print -quit 2>/dev/null)" ] ||
      { echo "$0: $run holds no checkpoint.cbor.zst (nor batch.json): nothing to pack" >&2; exit 1; }
    mkdir -p "$repo/runs"; tmp=$(mktemp -d "$repo/runs/.pack.XXXXXX")
    trap 'rm -rf "$tmp"' EXIT
    (cd "$run" && find . -type f ! -path '*/plots/*' ! -path '*/vtk/*' ! -name '*.tmp' | sort) |
    while IFS= read -r f; do
      mkdir -p "$tmp/$(dirname "$f")"
      if [[ "$f" == *.zst ]] || [[ "$f" == */oedometer.csv ]] || [ "$(stat -c %s "$run/$f")" -le 1000000 ]; then
        cp "$run/$f" "$tmp/$f"
      elif [ -e "$state/$f.zst" ] && zstd -q -d -c "$state/$f.zst" | cmp -s - "$run/$f"; then
        cp "$state/$f.zst" "$tmp/$f.zst"   # unchanged since the last pack (the sample): not compressed again
      else
        zstd -q -19 -T2 "$run/$f" -o "$tmp/$f.zst"
      fi
    done
    chmod 755 "$tmp"; rm -rf "$state"; mv "$tmp" "$state"; trap - EXIT
    echo "packed $run into $state ($(du -sh "$state" | cut -f1))"
    ;;
  unpack)
    [ -d "$state" ] || { echo "$0: no $state to unpack" >&2; exit 1; }
    mkdir -p "$run"
    (cd "$state" && find . -type f | sort) |
    while IFS= read -r f; do
      mkdir -p "$run/$(dirname "$f")"
      if [[ "$f" == *.zst ]] && [[ "$f" != */checkpoint.cbor.zst ]]; then
        zstd -q -d -f "$state/$f" -o "$run/${f%.zst}"
      else
        cp "$state/$f" "$run/$f"
      fi
    done
    echo "unpacked $state into $run"
    ;;
  *) usage ;;
esac
