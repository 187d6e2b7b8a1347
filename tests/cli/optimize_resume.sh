#!/usr/bin/env bash
# optimize_resume.sh CABLEPATH SCENARIO MOTION: an optimize run of one motion killed (SIGKILL) as soon as its checkpoint
# holds a finished PV, then run again into the same folder. The second run must restore exactly
# the PVs the checkpoint held and simulate exactly the others (the summary's "restored" and
# "simulated"), and write the pvs.csv and result.json of an uninterrupted run byte for byte.
set -euo pipefail
bin=$1
scenario=$2
motion=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(optimize "$scenario" --motion "$motion" --threads 2 --quiet --no-view --out)
"$bin" "${args[@]}" "$tmp/full" >"$tmp/full-summary.txt"

# Started directly (no subshell) and without the supervisor process, so that the kill reaches the
# process that writes.
"$bin" "${args[@]}" "$tmp/cut" --no-supervisor >/dev/null &
pid=$!
# A complete record: a whole JSON line with a PV index (journal lines hold "begin" instead).
complete='^\{.*"index":[0-9]+.*\}$'
records() { cat "$tmp"/cut/checkpoint/*.ckpt 2>/dev/null | grep -cE "$complete" || true; }
for _ in $(seq 1 12000); do
  [ "$(records)" -ge 1 ] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.005
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
if [ -e "$tmp/cut/result.json" ]; then
  echo "the run finished before it could be interrupted"
  exit 1
fi

# What the checkpoint holds, per segment (file <motion>.<segment>.ckpt): its complete records.
declare -A kept
total_kept=0
for f in "$tmp"/cut/checkpoint/*.ckpt; do
  name=$(basename "$f" .ckpt)
  kept[${name#*.}]=$({ grep -E "$complete" "$f" | grep -oE '"index":[0-9]+' || true; } | sort -u | wc -l)
  total_kept=$((total_kept + kept[${name#*.}]))
done
echo "interrupted with ${total_kept} PV(s) in the checkpoint: ${!kept[*]} -> ${kept[*]}"
[ "$total_kept" -ge 1 ] || { echo "no PV finished before the interruption"; exit 1; }

"$bin" "${args[@]}" "$tmp/cut" >"$tmp/summary.txt"
total_simulated=0
for seg in "${!kept[@]}"; do
  # The uninterrupted run: restored 0, simulated n (the PVs pruning left to simulate).
  n=$(grep -o "^  $seg: .*(restored 0, simulated [0-9]*" "$tmp/full-summary.txt" | grep -o '[0-9]*$') ||
    { echo "$seg: no counts in the uninterrupted run's summary"; cat "$tmp/full-summary.txt"; exit 1; }
  k=${kept[$seg]}
  grep -q "^  $seg: .*(restored $k, simulated $((n - k)), " "$tmp/summary.txt" ||
    { echo "$seg: expected restored $k, simulated $((n - k))"; cat "$tmp/summary.txt"; exit 1; }
  total_simulated=$((total_simulated + n - k))
done
[ "$total_simulated" -ge 1 ] || { echo "nothing left to simulate after the interruption"; exit 1; }
cmp "$tmp/full/pvs.csv" "$tmp/cut/pvs.csv"
cmp "$tmp/full/result.json" "$tmp/cut/result.json"
echo "resumed: restored ${total_kept}, simulated ${total_simulated}; pvs.csv and result.json identical"
