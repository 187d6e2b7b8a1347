#!/usr/bin/env bash
# simulate_failed_run.sh CABLEPATH DEFAULT_SCENARIO SOURCE_DIR: a fixed cable too short for its
# guides is not simulated: its files are still written, and the exit status is 3 (it was 0).
set -u
bin=$1 scenario=$2 src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
sed -e "s#urdf: ../robots#urdf: $src/data/robots#" -e "s#sub_segments: {C3: 32, C4: 64}#sub_segments: {C3: 2, C4: 64}#" \
  "$scenario" > "$tmp/short.yaml"
grep -q "C3: 2, C4: 64" "$tmp/short.yaml" || fail "the variant was not made"
"$bin" simulate "$tmp/short.yaml" --out "$tmp/out" > "$tmp/log" 2>&1
rc=$?
[ $rc -eq 3 ] || fail "exit $rc: $(cat "$tmp/log")"
grep -q "status: " "$tmp/log" || fail "no status line: $(cat "$tmp/log")"
for f in metrics.csv snapshots.csv markers.csv; do [ -f "$tmp/out/$f" ] || fail "$f not written"; done
echo "ok: exit 3"
