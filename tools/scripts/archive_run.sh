#!/usr/bin/env bash
# Keeps a finished run folder small enough to commit: Energy.dat thinned to rows
# at least DT apart in t (the last row always kept), summary.json and
# effective_param.toml; no recording. `engine growth` and `engine scan --reuse`
# read such a folder (README, "Each run writes").
# Usage: tools/scripts/archive_run.sh RUN_DIR DEST_DIR [DT, default 0.001]
set -euo pipefail
if [[ $# -lt 2 ]]; then
  echo "usage: $0 RUN_DIR DEST_DIR [DT]" >&2
  exit 2
fi
src=$1 dest=$2 dt=${3:-0.001}
for f in Energy.dat summary.json effective_param.toml; do
  if [[ ! -f "$src/$f" ]]; then
    echo "error: $src/$f missing (runs write effective_param.toml since 2026-12; see README)" >&2
    exit 2
  fi
done
mkdir -p "$dest"
cp "$src/summary.json" "$src/effective_param.toml" "$dest/"
awk -v dt="$dt" '
  /^#/ { print; next }
  { last = $0; if (!seen || $1 >= next_t) { print; seen = 1; next_t = $1 + dt; printed = $0 } }
  END { if (last != printed) print last }
' "$src/Energy.dat" > "$dest/Energy.dat"
echo "$dest: $(grep -vc '^#' "$dest/Energy.dat") rows of Energy.dat"
