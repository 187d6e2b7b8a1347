#!/usr/bin/env bash
# optimize_bad_motion.sh CABLEPATH MINI_SCENARIO SOURCE_DIR: a motion pose outside the joint limits
# is refused naming the scenario and the motion's key, before the output folder is made.
set -u
bin=$1 scenario=$2 src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
sed -e "s#urdf: ../../data/robots#urdf: $src/data/robots#" \
    -e "s#{joints_deg: \[10, -85, 175, 0, 115, 190\]}#{joints_deg: [1000, -85, 175, 0, 115, 190]}#" \
    "$scenario" > "$tmp/bad.yaml"
grep -q "1000, -85" "$tmp/bad.yaml" || fail "the variant was not made"
err=$("$bin" optimize "$tmp/bad.yaml" --motion nod --quiet --out "$tmp/out" 2>&1 >/dev/null) && fail "accepted"
grep -qF "scenario '$tmp/bad.yaml': key 'motions[0]': motion 'nod' pose 1: joint 'J1' = 1000 deg" <<<"$err" ||
  fail "unclear error: $err"
[ ! -e "$tmp/out" ] || fail "the output folder was made: $(ls -A "$tmp/out")"
echo "ok: $err"
