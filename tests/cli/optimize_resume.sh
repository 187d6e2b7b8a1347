#!/usr/bin/env bash
# optimize_resume.sh CABLEPATH SCENARIO: an optimize run killed (SIGKILL) as soon as its checkpoint
# holds a finished PV, then run again into the same folder. The second run must restore exactly
# the PVs the checkpoint held and simulate exactly the others (result.json's "restored" and
# "simulated", and the summary), and write the pvs.csv of an uninterrupted run byte for byte and
# its result.json but for those two counts.
set -euo pipefail
bin=$1
scenario=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(optimize "$scenario" --threads 2 --quiet --no-view --out)
"$bin" "${args[@]}" "$tmp/full" >/dev/null

# Started directly (no subshell), so that the kill reaches the process that writes.
"$bin" "${args[@]}" "$tmp/cut" >/dev/null &
pid=$!
records() { cat "$tmp"/cut/checkpoint/*.ckpt 2>/dev/null | grep -c ',end,#$' || true; }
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
  kept[${name#*.}]=$({ grep ',end,#$' "$f" || true; } | cut -d, -f1 | sort -u | wc -l)
  total_kept=$((total_kept + kept[${name#*.}]))
done
echo "interrupted with ${total_kept} PV(s) in the checkpoint: ${!kept[*]} -> ${kept[*]}"
[ "$total_kept" -ge 1 ] || { echo "no PV finished before the interruption"; exit 1; }

"$bin" "${args[@]}" "$tmp/cut" >"$tmp/summary.txt"
total_simulated=0
for seg in "${!kept[@]}"; do
  d0=$(grep -o "\"name\": \"$seg\", \"D0\": [0-9]*" "$tmp/full/result.json" | grep -o '[0-9]*$')
  k=${kept[$seg]}
  grep -q "\"name\": \"$seg\", \"D0\": $d0, \"D1\": [0-9]*, \"D2\": [0-9]*, \"restored\": 0, \"simulated\": $d0}" \
    "$tmp/full/result.json" || { echo "$seg: the uninterrupted run did not simulate all $d0 PVs"; exit 1; }
  grep -q "\"name\": \"$seg\", \"D0\": $d0, \"D1\": [0-9]*, \"D2\": [0-9]*, \"restored\": $k, \"simulated\": $((d0 - k))}" \
    "$tmp/cut/result.json" || { echo "$seg: expected restored $k, simulated $((d0 - k))"; cat "$tmp/cut/result.json"; exit 1; }
  grep -q "^  $seg: .*(restored $k, simulated $((d0 - k)))" "$tmp/summary.txt" || { cat "$tmp/summary.txt"; exit 1; }
  total_simulated=$((total_simulated + d0 - k))
done
[ "$total_simulated" -ge 1 ] || { echo "nothing left to simulate after the interruption"; exit 1; }
cmp "$tmp/full/pvs.csv" "$tmp/cut/pvs.csv"
strip() { sed -E 's/, "restored": [0-9]+, "simulated": [0-9]+//g' "$1"; }
cmp <(strip "$tmp/full/result.json") <(strip "$tmp/cut/result.json")
echo "resumed: restored ${total_kept}, simulated ${total_simulated}; pvs.csv and result.json identical"
