#!/usr/bin/env bash
# optimize_restart_stale.sh CABLEPATH SCENARIO SOURCE_DIR: a study folder whose checkpoints were written
# for other inputs (the scenario edited since) is refused, naming the file; with --restart-stale
# the old checkpoints are set aside (renamed *.stale, kept) and the study runs afresh, giving the
# outputs of a run into an empty folder byte for byte.
set -euo pipefail
bin=$1
scenario=$2
src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# A copy of the scenario at the same depth, its relative paths reaching the repository's data/.
mkdir -p "$tmp/tests/data"
ln -s "$src/data" "$tmp/data"
copy="$tmp/tests/data/$(basename "$scenario")"
cp "$scenario" "$copy"
run() { "$bin" optimize "$copy" --motion nod --threads 2 --quiet --no-view "$@"; }
run --out "$tmp/study" >/dev/null
echo "# edited after the first run" >>"$copy"
run --out "$tmp/study" >/dev/null 2>"$tmp/err" && fail "a folder of another study's checkpoints was accepted"
grep -q "nod.C3.ckpt' was written for other inputs or another build" "$tmp/err" || fail "$(cat "$tmp/err")"
run --out "$tmp/study" --restart-stale >/dev/null 2>"$tmp/err" || fail "--restart-stale: $(cat "$tmp/err")"
grep -q "set aside as .*nod.C3.ckpt.[0-9a-f]*.stale" "$tmp/err" || fail "not reported: $(cat "$tmp/err")"
ls "$tmp"/study/checkpoint/nod.C3.ckpt.*.stale >/dev/null || fail "the old checkpoint was not kept"
run --out "$tmp/fresh" >/dev/null
cmp "$tmp/fresh/pvs.csv" "$tmp/study/pvs.csv" || fail "pvs.csv differs from a fresh run's"
cmp "$tmp/fresh/result.json" "$tmp/study/result.json" || fail "result.json differs from a fresh run's"
# A folder of this study's own checkpoints resumes as before: nothing set aside.
run --out "$tmp/study" --restart-stale >/dev/null 2>"$tmp/err2" || fail "resume: $(cat "$tmp/err2")"
grep -q "set aside" "$tmp/err2" && fail "a current checkpoint was set aside: $(cat "$tmp/err2")"
# The same build's checkpoint set aside a second time is numbered, never written over the first.
cp "$scenario" "$copy"
run --out "$tmp/study" --restart-stale >/dev/null 2>/dev/null || fail "back to the first scenario"
echo "# edited after the first run" >>"$copy"
run --out "$tmp/study" --restart-stale >/dev/null 2>/dev/null || fail "the edited scenario again"
ls "$tmp"/study/checkpoint/nod.C3.ckpt.*.stale.1 >/dev/null || fail "the second set-aside overwrote the first"
# Whole cables: their one checkpoint likewise.
run --whole-cable --out "$tmp/whole" >/dev/null
cp "$scenario" "$copy"
run --whole-cable --out "$tmp/whole" --restart-stale >/dev/null 2>"$tmp/err3" || fail "whole: $(cat "$tmp/err3")"
ls "$tmp"/whole/checkpoint/nod+whole.ckpt.*.stale >/dev/null || fail "whole-cable checkpoint not set aside"
echo "ok"
