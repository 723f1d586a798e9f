#!/usr/bin/env bash
# Tests cmake/CheckLayering.cmake, the build's check that no file includes a header of a component above it or beside
# it (pcl_cad_tracking/components.txt). Run by CTest as layering_check:
#   1. the real tree passes;
#   2. a copy in which the tracker (core) includes a visualization header fails, naming the file and both components;
#   3. a copy in which io includes an evaluation header through a relative path fails the same way;
#   4. a copy with a source file that matches no component fails, naming the file.
# Usage: check_layering_test.sh SOURCE_DIR
set -euo pipefail
source_dir=$(cd "$1" && pwd)
check=$source_dir/cmake/CheckLayering.cmake
work=$(mktemp -d "${TMPDIR:-/tmp}/pcl_cad_tracking_layering.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() {
  echo "layering_check: $*" >&2
  exit 1
}
fresh_copy() {
  rm -rf "$work/tree"
  cp -r "$source_dir/pcl_cad_tracking" "$work/tree"
}
expect_refused() { # what, pattern the message must hold
  if cmake -DROOT="$work/tree" -P "$check" >"$work/out.log" 2>&1; then
    cat "$work/out.log"
    fail "$1: the check passed"
  fi
  grep -q -- "$2" "$work/out.log" || { cat "$work/out.log"; fail "$1: the message does not say '$2'"; }
  echo "refused as expected ($1): $(grep -m1 -o -- "$2" "$work/out.log")"
}

echo "== 1. the tree as it is"
cmake -DROOT="$source_dir/pcl_cad_tracking" -P "$check" || fail "the repository's own tree breaks its layering"

echo "== 2. an upward include in core"
fresh_copy
sed -i '1i #include <pcl/cad_tracking/visualization/plots.h>' "$work/tree/src/tracker/depth_tracker.cpp"
expect_refused "core includes visualization" \
  "src/tracker/depth_tracker.cpp (component core) includes pcl/cad_tracking/visualization/plots.h (component visualization)"

echo "== 3. an upward include through a relative path"
fresh_copy
touch "$work/tree/src/evaluation/private_helper.h"
sed -i '1i #include "../evaluation/private_helper.h"' "$work/tree/src/io/pose_io.cpp"
expect_refused "io includes evaluation" "src/io/pose_io.cpp (component io) includes ../evaluation/private_helper.h (component evaluation)"

echo "== 4. a file of no component"
fresh_copy
mkdir -p "$work/tree/src/unplanned"
echo "int unplanned = 0;" >"$work/tree/src/unplanned/stray.cpp"
expect_refused "a file of no component" "src/unplanned/stray.cpp belongs to no component"
echo "layering_check: ok"
