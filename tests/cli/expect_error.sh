#!/usr/bin/env bash
# expect_error.sh EXPECTED CMD ARGS...: passes when CMD exits non-zero and its stderr contains
# EXPECTED (a fixed string).
expected=$1
shift
err=$("$@" 2>&1 >/dev/null)
rc=$?
if [ $rc -eq 0 ]; then echo "expected failure, got exit 0"; exit 1; fi
if ! grep -qF -- "$expected" <<<"$err"; then
  echo "stderr lacks '$expected':"; echo "$err"; exit 1
fi
echo "ok: exit $rc, stderr: $err"
