#!/usr/bin/env bash
# optimize_threads.sh CABLEPATH SCENARIO: result.json is byte-identical for --threads 1 and 2.
set -euo pipefail
bin=$1
scenario=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" optimize "$scenario" --threads 1 --quiet --out "$tmp/one" >/dev/null
"$bin" optimize "$scenario" --threads 2 --quiet --out "$tmp/two" >/dev/null
cmp "$tmp/one/result.json" "$tmp/two/result.json"
cmp "$tmp/one/pvs.csv" "$tmp/two/pvs.csv"
grep -q '"D3"' "$tmp/one/result.json"
echo "identical: $(wc -c < "$tmp/one/result.json") bytes"
