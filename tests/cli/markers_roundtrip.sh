#!/usr/bin/env bash
# markers_roundtrip.sh CABLEPATH SCENARIO: `simulate` writes markers.csv (the default markers at
# the default times); compare-markers finds zero error against itself and exactly 1 mm against a
# copy with every x moved by 1 mm, and names a marker missing from the measured file.
set -euo pipefail
bin=$1
scenario=$2
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
"$bin" simulate "$scenario" --out "$d" >/dev/null
m=$d/markers.csv
head -1 "$m" | grep -qx 'pose,time_s,marker,segment,arc_mm,x_mm,y_mm,z_mm'
test "$(wc -l < "$m")" -eq 7   # header + 2 markers x 3 times
cut -d, -f1 "$m" | sort -u | tr '\n' ' ' | grep -qx 'pick pick..place place pose '
"$bin" compare-markers "$m" "$m" --json > "$d/self.json"
grep -q '"max_error_mm": 0.0' "$d/self.json"
awk -F, 'NR == 1 { print; next } { $6 = sprintf("%.6f", $6 + 1.0); print }' OFS=, "$m" | grep -v '^place,.*C4_mid' > "$d/measured.csv"
"$bin" compare-markers "$m" "$d/measured.csv" > "$d/table.txt"
cat "$d/table.txt"
grep -Eq '^  mean +1\.00 +1\.00 +1\.00$' "$d/table.txt"
grep -q 'not measured: C4_mid at place' "$d/table.txt"
echo ok
