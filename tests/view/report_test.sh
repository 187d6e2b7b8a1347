#!/usr/bin/env bash
# report_test.sh CABLEPATH SCENARIO NODE TESTDIR NODE_MODULES: optimize writes one .glb per motion
# and DIR/report.html; the .glb files validate; the report passes the browser checks of
# page_test.mjs (exit 77, skipped, without Chromium).
set -uo pipefail
bin=$1 scenario=$2 node=$3 dir=$4 modules=$5
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" optimize "$scenario" --threads 2 --quiet --out "$tmp/out" >"$tmp/log" || { cat "$tmp/log"; exit 1; }
grep -q "wrote $tmp/out/report.html" "$tmp/log" || { echo "no report.html in:"; cat "$tmp/log"; exit 1; }
n=$(ls "$tmp/out/view/"*.glb | wc -l)
[ "$n" -ge 1 ] || { echo "no .glb in $tmp/out/view"; exit 1; }
echo "$n .glb files"
for f in "$tmp/out/view/"*.glb; do NODE_PATH=$modules "$node" "$dir/validate_glb.mjs" "$f" || exit 1; done
embedded=$(grep -c '<script id="cablepath-glb-' "$tmp/out/report.html")
[ "$embedded" -eq "$n" ] || { echo "report.html embeds $embedded .glb, expected $n"; exit 1; }
NODE_PATH=$modules "$node" "$dir/page_test.mjs" "$tmp/out/report.html"
