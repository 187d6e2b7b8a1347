#!/usr/bin/env bash
# run_doc_example.sh BUILD_DIR MARKDOWN [FLAGS]: the first ```cmake block and the first ```cpp
# block of MARKDOWN (docs/EMBEDDING.md) as a project (CMakeLists.txt, main.cpp), built against the
# installed package and run by run_consumer.sh: the document's example cannot drift from the code.
set -euo pipefail
build_dir=$1
markdown=$2
flags=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
src=$(mktemp -d)
trap 'rm -rf "$src"' EXIT
# The lines between the first fence opening with ```LANG and the next closing fence.
block() {
  awk -v lang="$1" '
    !found && $0 == "```" lang { inside = 1; found = 1; next }
    inside && $0 == "```" { exit }
    inside { print }' "$markdown"
}
block cmake > "$src/CMakeLists.txt"
block cpp > "$src/main.cpp"
for f in CMakeLists.txt main.cpp; do
  if [ ! -s "$src/$f" ]; then
    echo "run_doc_example.sh: no $f block in $markdown" >&2
    exit 1
  fi
done
exe=$(sed -n 's/^add_executable(\([A-Za-z0-9_]*\) .*/\1/p' "$src/CMakeLists.txt" | head -1)
if [ -z "$exe" ]; then
  echo "run_doc_example.sh: the cmake block of $markdown has no add_executable" >&2
  exit 1
fi
bash "$here/run_consumer.sh" "$build_dir" "$src" "$flags" "$exe"
