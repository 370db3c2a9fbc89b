#!/usr/bin/env bash
# Joins a run and its resumption (`engine --resume FIRST/X.mcap --set IO.OutDir=RESUMED`)
# into one folder that `engine growth`, `engine scan --reuse` and
# archive_run.sh read as one run: FIRST's Energy.dat rows before the resumed
# snapshot's time, then all of RESUMED's (a resumed run repeats the snapshot's
# row); summary.json and effective_param.toml are RESUMED's, so CPU time and
# step counts in the summary are those of the resumed part only.
# Usage: tools/scripts/join_resumed.sh FIRST_DIR RESUMED_DIR OUT_DIR
set -euo pipefail
if [[ $# -ne 3 ]]; then
  echo "usage: $0 FIRST_DIR RESUMED_DIR OUT_DIR" >&2
  exit 2
fi
first=$1 resumed=$2 out=$3
for f in "$first/Energy.dat" "$resumed/Energy.dat" "$resumed/summary.json" "$resumed/effective_param.toml"; do
  if [[ ! -f $f ]]; then
    echo "error: $f missing (a resumed run writes summary.json when it finishes)" >&2
    exit 2
  fi
done
t0=$(awk '!/^#/ { print $1; exit }' "$resumed/Energy.dat")
if [[ -z $t0 ]]; then
  echo "error: $resumed/Energy.dat has no rows" >&2
  exit 2
fi
mkdir -p "$out"
cp "$resumed/summary.json" "$resumed/effective_param.toml" "$out/"
{
  awk -v t0="$t0" '/^#/ { print; next } $1 < t0 { print }' "$first/Energy.dat"
  grep -v '^#' "$resumed/Energy.dat"
} > "$out/Energy.dat"
echo "$out: rows before t = $t0 from $first, the rest from $resumed"
