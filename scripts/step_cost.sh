#!/bin/bash
# Cost per time step of two (binary, scenario) pairs, alternated: each is run
# with `sim` to t = T1 and to t = T2 on one thread and the difference of the
# wall times is divided by the steps between them (setup and the first
# transient left out). Prints one line per repetition and the mean ratio.
#
#   scripts/step_cost.sh OLD_BINARY OLD_SCENARIO NEW_BINARY NEW_SCENARIO [T1 T2 REPS]
#
# e.g. the step the defect regime's cost target was set from against today's:
#   git worktree add ../old 4eb0f0e && (cd ../old && cargo build --release)
#   cp ../old/target/release/activenem /tmp/activenem-4eb0f0e   # before building main again
#   scripts/step_cost.sh /tmp/activenem-4eb0f0e ../old/data/scenarios/circle_chaotic_x05.toml \
#       target/release/activenem data/scenarios/circle_chaotic_x05.toml
set -euo pipefail
[ $# -ge 4 ] || { sed -n 2,14p "$0"; exit 2; }
old_bin=$1 old_sc=$2 new_bin=$3 new_sc=$4
t1=${5:-20} t2=${6:-40} reps=${7:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export RAYON_NUM_THREADS=1
wall() { # binary scenario t_end -> seconds
  local s e
  s=$(date +%s.%N)
  "$1" sim "$2" --set run.t_end="$3" -o "$tmp/run" >/dev/null 2>&1 || { echo "sim failed: $1 $2 t_end=$3" >&2; exit 1; }
  e=$(date +%s.%N)
  rm -rf "$tmp/run"
  echo "$e - $s" | bc -l
}
dt() { grep -E '^\s*dt\s*=' "$1" | head -1 | sed 's/.*=\s*//; s/\s*#.*//'; }
steps_old=$(echo "($t2 - $t1) / $(dt "$old_sc")" | bc -l)
steps_new=$(echo "($t2 - $t1) / $(dt "$new_sc")" | bc -l)
sum=0
for rep in $(seq "$reps"); do
  o=$(echo "($(wall "$old_bin" "$old_sc" "$t2") - $(wall "$old_bin" "$old_sc" "$t1")) * 1000 / $steps_old" | bc -l)
  n=$(echo "($(wall "$new_bin" "$new_sc" "$t2") - $(wall "$new_bin" "$new_sc" "$t1")) * 1000 / $steps_new" | bc -l)
  r=$(echo "$n / $o" | bc -l)
  sum=$(echo "$sum + $r" | bc -l)
  printf 'rep %d: old %.3f ms/step, new %.3f ms/step, ratio %.3f\n' "$rep" "$o" "$n" "$r"
done
printf 'mean ratio new / old: %.3f\n' "$(echo "$sum / $reps" | bc -l)"
