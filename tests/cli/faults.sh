#!/usr/bin/env bash
# faults.sh MODE CABLEPATH SCENARIO: the fault model of docs/RELIABILITY.md, end to end.
#   crash      a PV that aborts its process (injected) is recorded as crashed; every other PV's
#              row of pvs.csv equals an unfaulted run's, at 2 threads (the other PV in flight is
#              simulated again, alone).
#   disk_full  the file-size limit (RLIMIT_FSIZE, as a full disk) stops the run with an error
#              naming the file and the reason, leaves no *.tmp, and the run resumed without the
#              limit gives the unfaulted pvs.csv and result.json.
#   lock       a second run into a folder in use is refused.
set -uo pipefail
mode=$1 bin=$2 scenario=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$bin" optimize "$scenario" --threads 2 --quiet --no-view --out "$tmp/ref" >/dev/null || fail "reference run"
case $mode in
crash)
  # Exhaustive, both runs: pruned, the crashed PV (a failure) would rightly decide its windows
  # without some of the others.
  "$bin" optimize "$scenario" --threads 2 --quiet --no-view --exhaustive --out "$tmp/ref-all" >/dev/null ||
    fail "exhaustive reference run"
  CABLEPATH_INJECT_CRASH=nod:C3:5 "$bin" optimize "$scenario" --threads 2 --quiet --no-view --exhaustive --out "$tmp/crash" \
    >/dev/null 2>"$tmp/err" || fail "the crashed PV ended the study: $(cat "$tmp/err")"
  grep -q "while simulating PV 5 of nod.C3; it is recorded as crashed" "$tmp/err" || fail "no warning: $(cat "$tmp/err")"
  grep -q '^nod,C3,5,.*,crashed,crashed,' "$tmp/crash/pvs.csv" || fail "PV C3:5 not crashed: $(grep '^nod,C3,5,' "$tmp/crash/pvs.csv")"
  diff <(grep -v '^nod,C3,5,' "$tmp/ref-all/pvs.csv") <(grep -v '^nod,C3,5,' "$tmp/crash/pvs.csv") || fail "other PVs differ"
  # Resumed, the crashed record stays (it is a result, not an interruption).
  "$bin" optimize "$scenario" --threads 1 --quiet --no-view --exhaustive --out "$tmp/crash" >/dev/null || fail "resume"
  grep -q '^nod,C3,5,.*,crashed,crashed,' "$tmp/crash/pvs.csv" || fail "crashed record lost on resume"
  ;;
disk_full)
  # 3 KiB per file: the first checkpoint fills it part-way through the study.
  (ulimit -f 3; trap '' XFSZ; exec "$bin" optimize "$scenario" --threads 2 --quiet --no-view --out "$tmp/full") \
    >/dev/null 2>"$tmp/err" && fail "a run past the file-size limit reported success"
  grep -q "File too large" "$tmp/err" || fail "the error does not give the reason: $(cat "$tmp/err")"
  grep -q "checkpoint/nod\.C[34]\.ckpt" "$tmp/err" || fail "the error does not name the file: $(cat "$tmp/err")"
  [ -z "$(find "$tmp/full" -name '*.tmp')" ] || fail "temporaries left: $(find "$tmp/full" -name '*.tmp')"
  [ ! -e "$tmp/full/result.json" ] || fail "result.json written by a failed run"
  "$bin" optimize "$scenario" --threads 2 --quiet --no-view --out "$tmp/full" >/dev/null 2>"$tmp/err2" \
    || fail "resume after the full disk: $(cat "$tmp/err2")"
  cmp "$tmp/ref/pvs.csv" "$tmp/full/pvs.csv" || fail "pvs.csv differs after resuming"
  cmp "$tmp/ref/result.json" "$tmp/full/result.json" || fail "result.json differs after resuming"
  ;;
lock)
  mkdir -p "$tmp/busy"
  flock -n "$tmp/busy/.lock" "$bin" optimize "$scenario" --quiet --no-view --out "$tmp/busy" >/dev/null 2>"$tmp/err" \
    && fail "a second run shared the folder"
  grep -q "is in use by another cablepath run" "$tmp/err" || fail "$(cat "$tmp/err")"
  ;;
*) fail "unknown mode $mode" ;;
esac
echo "ok: $mode"
