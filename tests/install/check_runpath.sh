#!/usr/bin/env bash
# check_runpath.sh PREFIX FILE...: each FILE (an installed executable, library or Python module)
# finds cablepath's libraries in the install tree PREFIX by itself: its RUNPATH, $ORIGIN expanded,
# leads to the libraries' folder (the one holding cmake/cablepath/cablepathConfig.cmake); every
# libcablepath_* it needs (NEEDED) is installed there; and the dynamic loader (ldd) resolves each
# libcablepath_* it loads, directly or through another, to that folder, none to the build tree.
# A static build's files need no cablepath library, but their RUNPATH is checked the same way, so
# a wrong one is caught without building the shared libraries.
set -euo pipefail
prefix=$(cd "$1" && pwd -P)
shift
fail() {
  echo "check_runpath.sh: $*" >&2
  exit 1
}
config=$(find "$prefix" -path '*/cmake/cablepath/cablepathConfig.cmake' | head -1)
[ -n "$config" ] || fail "no cmake/cablepath/cablepathConfig.cmake under $prefix"
libdir=$(cd "${config%/cmake/cablepath/cablepathConfig.cmake}" && pwd -P)
[ $# -gt 0 ] || fail "no file to check"
for file in "$@"; do
  [ -f "$file" ] || fail "$file: not installed"
  origin=$(cd "$(dirname "$file")" && pwd -P)
  runpath=$(readelf -d "$file" | sed -n 's/.*(\(RUNPATH\|RPATH\)).*\[\(.*\)\]$/\2/p' | head -1)
  [ -n "$runpath" ] || fail "$file: no RUNPATH (it cannot find $libdir)"
  leads=0
  IFS=: read -ra entries <<<"$runpath"
  for entry in "${entries[@]}"; do
    dir=${entry//\$ORIGIN/$origin}
    dir=${dir//\$\{ORIGIN\}/$origin}
    if [ -d "$dir" ] && [ "$(cd "$dir" && pwd -P)" = "$libdir" ]; then
      leads=1
    fi
  done
  [ $leads = 1 ] || fail "$file: RUNPATH '$runpath' does not lead to the libraries' folder $libdir"
  for needed in $(readelf -d "$file" | sed -n 's/.*(NEEDED).*\[\(libcablepath_[^]]*\)\]$/\1/p'); do
    [ -e "$libdir/$needed" ] || fail "$file needs $needed, which is not installed in $libdir"
  done
  while read -r name arrow path _; do
    [ "$arrow" = "=>" ] || continue
    [ "$path" != "not" ] || fail "$file: $name not found by the dynamic loader"
    resolved=$(cd "$(dirname "$path")" && pwd -P)
    [ "$resolved" = "$libdir" ] || fail "$file: $name loaded from $path, not from $libdir"
  done < <(env -u LD_LIBRARY_PATH ldd "$file" | grep 'libcablepath_' || true)
done
