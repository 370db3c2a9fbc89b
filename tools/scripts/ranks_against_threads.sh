#!/usr/bin/env bash
# Times a resumed segment of a run on 1 process × 2 threads and on 2 MPI ranks
# × 1 thread, alternating, and prints the wall-clock ratio (whole process and
# in the loop), the step sets' seconds of each, and for the 2-rank run every
# rank's sets with the seconds spent in collective calls (summary.json).
# The host's speed drifts: compare pairs, and run the 2-rank one first in
# some (FIRST=ranks).
# Usage: tools/scripts/ranks_against_threads.sh ENGINE ENGINE_MPI RECORDING TEND [PAIRS, default 1] [OUT, default a temporary folder]
# e.g. the 3e5 collapse's core phase (docs/notes/distributed_runs.md):
#   tools/scripts/ranks_against_threads.sh target/release/engine engine-mpi \
#     runs/c3e5/mhd_collapse.mcap 0.5375 3
set -euo pipefail
if [[ $# -lt 4 ]]; then
  echo "usage: $0 ENGINE ENGINE_MPI RECORDING TEND [PAIRS] [OUT]" >&2
  exit 2
fi
plain=$1 mpi=$2 recording=$3 tend=$4 pairs=${5:-1}
out=${6:-$(mktemp -d)}
for f in "$plain" "$mpi" "$recording"; do
  [[ -e "$f" ]] || { echo "error: $f does not exist" >&2; exit 2; }
done
command -v mpiexec > /dev/null || { echo "error: no mpiexec (see docs/distributed_runs.md)" >&2; exit 2; }
run() { # run LAYOUT DIR: prints the process's wall seconds
  local start end
  start=$(date +%s.%N)
  if [[ $1 == threads ]]; then
    "$plain" --resume "$recording" --set IO.OutDir="$2" --set Time.TEnd="$tend" --threads 2 --quiet > /dev/null
  else
    mpiexec -n 2 "$mpi" --resume "$recording" --set IO.OutDir="$2" --set Time.TEnd="$tend" --threads 1 --quiet > /dev/null
  fi
  end=$(date +%s.%N)
  python3 -c "print($end - $start)"
}
for k in $(seq 1 "$pairs"); do
  one=$out/threads_$k two=$out/ranks_$k
  rm -rf "$one" "$two"
  if [[ ${FIRST:-threads} == ranks ]]; then
    w2=$(run ranks "$two"); w1=$(run threads "$one")
  else
    w1=$(run threads "$one"); w2=$(run ranks "$two")
  fi
  python3 - "$one" "$two" "$w1" "$w2" "$k" << 'PY'
import json, sys
one, two, w1, w2, k = sys.argv[1:]
a = json.load(open(one + "/summary.json"))
b = json.load(open(two + "/summary.json"))
w1, w2 = float(w1), float(w2)
print(f"pair {k}: process 1x2 {w1:.1f} s, 2x1 {w2:.1f} s ({w1 / w2:.3f}); "
      f"in the loop {a['wall_seconds']:.1f} / {b['wall_seconds']:.1f} s "
      f"({a['wall_seconds'] / b['wall_seconds']:.3f}); steps {a['steps']} / {b['steps']}; "
      f"energy error {a['energy_rel_error']:.4e} / {b['energy_rel_error']:.4e}")
def sets(s):
    return {n: round(v, 1) for n, v in sorted(s.items(), key=lambda x: -x[1]) if v >= 0.1}
print("  1x2 sets:", sets(a["step_set_seconds"]), "sum", round(sum(a["step_set_seconds"].values()), 1))
r = b.get("ranks", {})
for rank, (s, c) in enumerate(zip(r.get("step_set_seconds_by_rank", []),
                                  r.get("step_set_collective_seconds_by_rank", []))):
    print(f"  2x1 rank {rank} sets (in collectives):",
          {n: (round(v, 1), round(c[n], 1)) for n, v in sorted(s.items(), key=lambda x: -x[1]) if v >= 0.1},
          "sum", round(sum(s.values()), 1))
PY
done
echo "runs in $out"
