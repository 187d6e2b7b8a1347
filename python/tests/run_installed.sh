#!/usr/bin/env bash
# Installs the built project into a temporary prefix and imports cablepath from there (and only
# from there: the build tree is not on the path), then runs a cantilever and loads a scenario.
set -euo pipefail
build_dir=$1
python=$2
site=$3  # CABLEPATH_PYTHON_INSTALL_DIR, relative to the prefix
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" >/dev/null
test -f "$tmp/prefix/$site/cablepath/__init__.py"
# The compiled part finds the libraries it needs (a BUILD_SHARED_LIBS=ON build's) in the prefix.
bash "$(dirname "$0")/../../tests/install/check_runpath.sh" "$tmp/prefix" "$tmp/prefix/$site"/cablepath/_cablepath*.so
cd "$tmp"
PYTHONPATH="$tmp/prefix/$site" "$python" - "$tmp/prefix/$site" "$(dirname "$0")/../../tests/data/mini-scenario.yaml" <<'PY'
import os
import sys

import cablepath

site, scenario = sys.argv[1], sys.argv[2]
assert os.path.dirname(cablepath.__file__) == os.path.join(site, "cablepath"), cablepath.__file__
assert os.path.dirname(cablepath._cablepath.__file__) == os.path.join(site, "cablepath"), cablepath._cablepath.__file__
r = cablepath.cantilever(length_mm=100, mass_per_m=0.08, bend_stiffness=0.071)
assert r.settled and r.status.ok, r.status
assert abs(r.tip_drop - r.reference_drop) < 0.005 * 0.1, (r.tip_drop, r.reference_drop)  # 0.5% of L
assert cablepath.load_scenario(scenario).motions == ["nod", "turn-j4"]
print("cablepath %s from %s: tip drop %.3f mm" % (cablepath.__version__, site, r.tip_drop * 1e3))
PY
