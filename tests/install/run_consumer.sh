#!/usr/bin/env bash
# Installs the built project into a temporary prefix, then configures, builds and runs a tiny
# consumer that finds it with find_package(cablepath).
set -euo pipefail
build_dir=$1
consumer_src=$2
flags=${3:-}  # the sanitizer flags of a -DCABLEPATH_SANITIZE=ON build, which the consumer needs too
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" >/dev/null
cmake -S "$consumer_src" -B "$tmp/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" >/dev/null
cmake --build "$tmp/build" >/dev/null
"$tmp/build/consumer"
