#!/usr/bin/env bash
# optimize_threads.sh CABLEPATH SCENARIO [EXPECTED]: result.json (and pvs.csv, programs.csv) are byte-identical
# for --threads 1 and 2, and for --lanes 1 (each PV stepped alone), and result.json contains EXPECTED (default:
# the D3 key).
set -euo pipefail
bin=$1
scenario=$2
expected=${3:-'"D3"'}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" optimize "$scenario" --threads 1 --quiet --out "$tmp/one" >/dev/null
"$bin" optimize "$scenario" --threads 2 --quiet --out "$tmp/two" >/dev/null
"$bin" optimize "$scenario" --threads 2 --lanes 1 --quiet --no-view --out "$tmp/alone" >/dev/null
for other in two alone; do
  cmp "$tmp/one/result.json" "$tmp/$other/result.json"
  cmp "$tmp/one/pvs.csv" "$tmp/$other/pvs.csv"
  cmp "$tmp/one/programs.csv" "$tmp/$other/programs.csv"
done
grep -qF -- "$expected" "$tmp/one/result.json"
echo "identical: $(wc -c < "$tmp/one/result.json") bytes"
