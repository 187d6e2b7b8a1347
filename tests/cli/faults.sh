#!/usr/bin/env bash
# faults.sh MODE CABLEPATH SCENARIO: the fault model of docs/RELIABILITY.md, end to end, on the
# scenario's motion `nod` (one motion keeps each mode within the time limit under the sanitizers).
#   crash      a PV that aborts its process (injected) is recorded as crashed; every other PV's
#              row of pvs.csv equals an unfaulted run's, at 2 threads (the other PVs in flight, of
#              the other thread and of the crashed PV's group, are simulated again, one at a time);
#              resumed, the crashed record stays.
#   kill       a PV whose process is killed by SIGKILL (as by the out-of-memory killer; injected)
#              is recorded as crashed; every other PV's row equals an unfaulted run's.
#   hang       a PV that never ends (injected) is stopped by --pv-timeout and recorded as crashed;
#              every other PV's row equals an unfaulted run's.
#   hang_group a PV whose motion never ends (injected) while stepped with others of its length:
#              the group is stopped after its size times --pv-timeout and its PVs simulated again
#              one at a time; then the PV alone is stopped and recorded as crashed; every other
#              PV's row equals an unfaulted run's.
#   disk_full  the file-size limit (RLIMIT_FSIZE, as a full disk) stops the run with an error
#              naming the file and the reason, leaves no *.tmp, and the run resumed without the
#              limit gives the unfaulted pvs.csv and result.json.
#   lock       a second run into a folder in use is refused.
#   stop       SIGTERM to the supervisor stops its worker too (exit 143, no process left) and the
#              rerun gives the unfaulted pvs.csv and result.json.
set -uo pipefail
mode=$1 bin=$2 scenario=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
optimize() { "$bin" optimize "$scenario" --motion nod --threads 2 --quiet --no-view "$@"; }
# The unfaulted reference (pruned, or with --exhaustive); its wall time in whole seconds in $ref_s.
reference() {
  local start=$SECONDS
  optimize "$@" --out "$tmp/ref" >/dev/null || fail "reference run"
  ref_s=$((SECONDS - start + 1))
}
# crash, kill and hang: exhaustive (pruned, the crashed PV, a failure, would rightly decide its
# windows without some of the others), PV C3:5 faulted.
faulted() {  # VAR=VALUE EXPECTED-WARNING [OPTION...]
  local env=$1 warning=$2
  shift 2
  env "$env" "$bin" optimize "$scenario" --motion nod --threads 2 --quiet --no-view --exhaustive "$@" \
    --out "$tmp/faulted" >/dev/null 2>"$tmp/err" || fail "the faulted PV ended the study: $(cat "$tmp/err")"
  grep -q "$warning" "$tmp/err" || fail "no warning '$warning': $(cat "$tmp/err")"
  grep -q '^nod,C3,5,.*,crashed,crashed,' "$tmp/faulted/pvs.csv" ||
    fail "PV C3:5 not crashed: $(grep '^nod,C3,5,' "$tmp/faulted/pvs.csv")"
  diff <(grep -v '^nod,C3,5,' "$tmp/ref/pvs.csv") <(grep -v '^nod,C3,5,' "$tmp/faulted/pvs.csv") ||
    fail "other PVs differ"
}
case $mode in
crash)
  reference --exhaustive
  faulted CABLEPATH_INJECT_CRASH=nod:C3:5 "while simulating PV 5 of nod.C3; it is recorded as crashed"
  # Resumed, the crashed record stays (it is a result, not an interruption).
  "$bin" optimize "$scenario" --motion nod --threads 1 --quiet --no-view --exhaustive --out "$tmp/faulted" \
    >/dev/null || fail "resume"
  grep -q '^nod,C3,5,.*,crashed,crashed,' "$tmp/faulted/pvs.csv" || fail "crashed record lost on resume"
  ;;
kill)
  reference --exhaustive
  faulted CABLEPATH_INJECT_KILL=nod:C3:5 \
    "killed (SIGKILL, not sent by cablepath.*while simulating PV 5 of nod.C3; it is recorded as crashed"
  ;;
hang)
  # The time-out: no unfaulted PV may reach it, on this build (the sanitizers' is some 60 times
  # slower): the reference run's whole wall time, at least 2 s.
  reference --exhaustive
  timeout=$((ref_s > 2 ? ref_s : 2))
  faulted CABLEPATH_INJECT_HANG=nod:C3:5 \
    "PV 5 of nod.C3 hung (no result after [0-9.]* s (the PV time-out, --pv-timeout, is $timeout s)" \
    --pv-timeout "$timeout"
  ;;
hang_group)
  reference --exhaustive
  timeout=$((ref_s > 2 ? ref_s : 2))
  faulted CABLEPATH_INJECT_HANG_MOTION=nod:C3:5 \
    "PV 5 of nod.C3 hung (no result after [0-9.]* s (the PV time-out, --pv-timeout, is $timeout s)" \
    --pv-timeout "$timeout"
  grep -q "PVs stepped together from PV [0-9]* gave no result after" "$tmp/err" ||
    fail "the group's hang was not reported: $(cat "$tmp/err")"
  ;;
disk_full)
  reference
  # 3 KiB per file: the first checkpoint fills it part-way through the study.
  (ulimit -f 3; trap '' XFSZ; exec "$bin" optimize "$scenario" --motion nod --threads 2 --quiet --no-view \
    --out "$tmp/full") >/dev/null 2>"$tmp/err" && fail "a run past the file-size limit reported success"
  grep -q "File too large" "$tmp/err" || fail "the error does not give the reason: $(cat "$tmp/err")"
  grep -q "checkpoint/nod\.C[34]\.ckpt" "$tmp/err" || fail "the error does not name the file: $(cat "$tmp/err")"
  [ -z "$(find "$tmp/full" -name '*.tmp')" ] || fail "temporaries left: $(find "$tmp/full" -name '*.tmp')"
  [ ! -e "$tmp/full/result.json" ] || fail "result.json written by a failed run"
  optimize --out "$tmp/full" >/dev/null 2>"$tmp/err2" || fail "resume after the full disk: $(cat "$tmp/err2")"
  cmp "$tmp/ref/pvs.csv" "$tmp/full/pvs.csv" || fail "pvs.csv differs after resuming"
  cmp "$tmp/ref/result.json" "$tmp/full/result.json" || fail "result.json differs after resuming"
  ;;
lock)
  mkdir -p "$tmp/busy"
  flock -n "$tmp/busy/.lock" "$bin" optimize "$scenario" --quiet --no-view --out "$tmp/busy" >/dev/null 2>"$tmp/err" \
    && fail "a second run shared the folder"
  grep -q "is in use by another cablepath run" "$tmp/err" || fail "$(cat "$tmp/err")"
  ;;
stop)
  reference
  # The injected hang keeps the worker running until the signal; no time-out.
  CABLEPATH_INJECT_HANG=nod:C3:5 "$bin" optimize "$scenario" --motion nod --threads 2 --quiet --no-view \
    --pv-timeout 0 --out "$tmp/stop" >/dev/null 2>"$tmp/err" &
  pid=$!
  for _ in $(seq 600); do
    [ -n "$(pgrep -P "$pid")" ] && [ -s "$tmp/stop/checkpoint/nod.C3.ckpt" ] && break
    sleep 0.1
  done
  worker=$(pgrep -P "$pid") || fail "no worker process"
  kill -TERM "$pid"
  wait "$pid"
  rc=$?
  [ "$rc" -eq 143 ] || fail "exit $rc after SIGTERM, expected 143: $(cat "$tmp/err")"
  for _ in $(seq 50); do kill -0 "$worker" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$worker" 2>/dev/null && fail "the worker $worker outlived its supervisor"
  optimize --out "$tmp/stop" >/dev/null 2>"$tmp/err2" || fail "rerun after the stop: $(cat "$tmp/err2")"
  cmp "$tmp/ref/pvs.csv" "$tmp/stop/pvs.csv" || fail "pvs.csv differs after the rerun"
  cmp "$tmp/ref/result.json" "$tmp/stop/result.json" || fail "result.json differs after the rerun"
  ;;
*) fail "unknown mode $mode" ;;
esac
echo "ok: $mode"
