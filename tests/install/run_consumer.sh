#!/usr/bin/env bash
# run_consumer.sh BUILD_DIR CONSUMER_SRC [FLAGS [EXECUTABLE]]: installs the built project into a
# temporary prefix, then configures, builds and runs a consumer (a CMake project that finds the
# package with find_package(cablepath 0.2)); exits with the consumer's status.
set -euo pipefail
build_dir=$1
consumer_src=$2
flags=${3:-}  # the sanitizer flags of a -DCABLEPATH_SANITIZE=ON build, which the consumer needs too
exe=${4:-consumer}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" >/dev/null
# Only the API is installed: the solver's inside stays out.
for internal in engine/scratch.h engine/stages.h engine/cholesky6.h; do
  if [ -e "$tmp/prefix/include/cablepath/$internal" ]; then
    echo "run_consumer.sh: internal header $internal was installed" >&2
    exit 1
  fi
done
# The command line and the libraries (a BUILD_SHARED_LIBS=ON build's) find the installed libraries.
bash "$(dirname "$0")/check_runpath.sh" "$tmp/prefix" "$tmp/prefix/bin/cablepath" \
  $(find "$tmp/prefix" -name 'libcablepath_*.so*' -type f)
cmake -S "$consumer_src" -B "$tmp/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" >/dev/null
cmake --build "$tmp/build" >/dev/null
"$tmp/build/$exe"
