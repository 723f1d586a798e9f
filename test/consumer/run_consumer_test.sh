#!/usr/bin/env bash
# The installed package as an outside project sees it (run by CTest as package_consumer):
#   1. `cmake --install` into a fresh prefix: library with a versioned SONAME, headers, CMake package, pkg-config file,
#      programs, documentation; an installed program runs from there;
#   2. test/consumer/ configured with find_package(pcl_cad_tracking) against that prefix, built and run; then the
#      core-only consumer (CXX only, COMPONENTS core) and the ViSP-readers consumer (COMPONENTS core io), each
#      checked with ldd to load no VTK, OpenNI2, X11 or OpenGL library;
#   3. a file built with nothing but `pkg-config --cflags --libs pcl_cad_tracking`, run;
#   4. `cpack -G DEB`: the package's metadata and files, then the consumer built against the .deb's extracted files.
# Usage: run_consumer_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build_dir=$(cd "$1" && pwd)
source_dir=$(cd "$2" && pwd)
# A sanitizer build's library needs its consumers built by the same compiler with the same -fsanitize flags (the
# sanitizer runtime is the compiler's); test/CMakeLists.txt sets these then.
consumer_cxx=${PCL_CAD_TRACKING_CONSUMER_CXX:-c++}
consumer_flags=${PCL_CAD_TRACKING_CONSUMER_FLAGS:-}
work=$(mktemp -d "${TMPDIR:-/tmp}/pcl_cad_tracking_consumer.XXXXXX")
trap 'rm -rf "$work"' EXIT

fail() {
  echo "package_consumer: $*" >&2
  exit 1
}
expect_file() {
  [[ -e "$1" ]] || fail "missing after install: ${1#"$work"/}"
}

echo "== 1. cmake --install --prefix $work/prefix"
cmake --install "$build_dir" --prefix "$work/prefix" >"$work/install.log"
prefix=$work/prefix
libdir=$(cd "$prefix" && ls -d lib/x86_64-linux-gnu 2>/dev/null || echo lib)
for component in core io vtk openni2 simulation evaluation visualization; do
  expect_file "$prefix/$libdir/libpcl_cad_tracking_$component.so"
  expect_file "$prefix/$libdir/pkgconfig/pcl_cad_tracking_$component.pc"
done
expect_file "$prefix/$libdir/cmake/pcl_cad_tracking/pcl_cad_trackingConfig.cmake"
expect_file "$prefix/$libdir/cmake/pcl_cad_tracking/pcl_cad_trackingConfigVersion.cmake"
expect_file "$prefix/$libdir/cmake/pcl_cad_tracking/pcl_cad_trackingTargets.cmake"
expect_file "$prefix/$libdir/pkgconfig/pcl_cad_tracking.pc"
expect_file "$prefix/include/pcl_cad_tracking-0.1/pcl/cad_tracking/registration/projective_icp.h"
expect_file "$prefix/include/pcl_cad_tracking-0.1/pcl/cad_tracking/registration/impl/projective_icp.hpp"
expect_file "$prefix/bin/pcl_cad_track"
expect_file "$prefix/share/doc/pcl_cad_tracking/README.md"
expect_file "$prefix/share/doc/pcl_cad_tracking/ACCURACY.md"
soname=$(readelf -d "$prefix/$libdir/libpcl_cad_tracking_core.so" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
[[ "$soname" == "libpcl_cad_tracking_core.so.0.1" ]] ||
  fail "SONAME is '$soname', expected libpcl_cad_tracking_core.so.0.1"
expect_file "$prefix/$libdir/$soname"
echo "SONAME $soname"
# The installed program must load the installed library, not the build tree's.
loaded=$(ldd "$prefix/bin/pcl_cad_track" | sed -n 's/.*libpcl_cad_tracking_core[^ ]* => \([^ ]*\).*/\1/p')
loaded=$(realpath "$loaded")
[[ "$loaded" == "$prefix/$libdir/"* ]] || fail "installed pcl_cad_track loads '$loaded'"
"$prefix/bin/pcl_cad_track" -frames 3 -no_auto_init -out "$work/track" >"$work/track.log" 2>&1 ||
  { cat "$work/track.log"; fail "the installed pcl_cad_track failed"; }
grep -q "frames tracked: 3 of 3" "$work/track.log" || { cat "$work/track.log"; fail "installed pcl_cad_track output"; }
echo "installed pcl_cad_track: $(grep 'frames tracked' "$work/track.log")"
# ONI: OpenNI2, loaded through the installed libOpenNI2.so.0 link, finds the installed virtual-device driver and
# Debian's OniFile in <libdir>/OpenNI2/Drivers: a recording made and played back (OniFile counts its frames).
expect_file "$prefix/$libdir/OpenNI2/Drivers/libpcl_cad_tracking_oni_driver.so.0"
expect_file "$prefix/$libdir/OpenNI2/Drivers/libOniFile.so.0"
"$prefix/bin/pcl_cad_record_oni" -sequence castle-simu -frames 3 -out "$work/castle.oni" >"$work/record.log" 2>&1 ||
  { cat "$work/record.log"; fail "the installed pcl_cad_record_oni failed"; }
grep -q "recorded 3 frames" "$work/record.log" || { cat "$work/record.log"; fail "installed pcl_cad_record_oni output"; }
echo "installed pcl_cad_record_oni: $(head -c 60 "$work/record.log")..."

build_consumer() { # prefix, build folder[, consumer folder, program]
  local folder=${3:-$source_dir/test/consumer} program=${4:-consumer}
  cmake -S "$folder" -B "$2" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$1" \
    -DCMAKE_CXX_COMPILER="$consumer_cxx" -DCMAKE_CXX_FLAGS="$consumer_flags" -DCMAKE_EXE_LINKER_FLAGS="$consumer_flags" \
    >"$2.configure.log" 2>&1 || { cat "$2.configure.log"; fail "find_package(pcl_cad_tracking) against $1 failed"; }
  cmake --build "$2" >"$2.build.log" 2>&1 || { cat "$2.build.log"; fail "the consumer did not build against $1"; }
  "$2/$program" || fail "the $program built against $1 failed"
}
# No library of VTK, OpenNI2, X11 or OpenGL among those a program loads (ldd: its whole dependency tree).
expect_lean() { # program
  local heavy
  heavy=$(ldd "$1" | grep -E 'libvtk|libOpenNI2|libX11|libGL|libOpenGL|libpcl_io|libpcl_visualization' || true)
  [[ -z "$heavy" ]] || fail "$(basename "$1") loads $(echo "$heavy" | awk '{print $1}' | tr '\n' ' ')"
  echo "$(basename "$1"): ldd lists $(ldd "$1" | wc -l) libraries, none of VTK, OpenNI2, X11, GL, pcl_io, pcl_visualization"
}
build_lean_consumers() { # prefix, build folder prefix
  build_consumer "$1" "$2_core" "$source_dir/test/consumer/core_only" core_consumer
  expect_lean "$2_core/core_consumer"
  build_consumer "$1" "$2_visp" "$source_dir/test/consumer/visp_readers" visp_consumer
  expect_lean "$2_visp/visp_consumer"
}

echo "== 2. find_package(pcl_cad_tracking) from an outside project"
build_consumer "$prefix" "$work/consumer"
build_lean_consumers "$prefix" "$work/lean"

echo "== 3. pkg-config"
export PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig"
[[ "$(pkg-config --modversion pcl_cad_tracking)" == "0.1.0" ]] || fail "pkg-config --modversion"
# shellcheck disable=SC2046
# shellcheck disable=SC2086 # consumer_flags is a list of flags
"$consumer_cxx" "$source_dir/test/consumer/pkgconfig_consumer.cpp" -o "$work/pkgconfig_consumer" $consumer_flags \
  $(pkg-config --cflags --libs pcl_cad_tracking) -Wl,-rpath,"$prefix/$libdir" || fail "pkg-config build"
"$work/pkgconfig_consumer" || fail "the pkg-config consumer failed"
# The same against the core component's file alone: it must be complete by itself (PCL's and Eigen's flags).
# shellcheck disable=SC2046
# shellcheck disable=SC2086 # consumer_flags is a list of flags
"$consumer_cxx" "$source_dir/test/consumer/pkgconfig_consumer.cpp" -o "$work/pkgconfig_core_consumer" $consumer_flags \
  $(pkg-config --cflags --libs pcl_cad_tracking_core) -Wl,-rpath,"$prefix/$libdir" || fail "pkg-config core build"
"$work/pkgconfig_core_consumer" || fail "the pkg-config core consumer failed"
expect_lean "$work/pkgconfig_core_consumer"
unset PKG_CONFIG_PATH

echo "== 4. cpack -G DEB"
(cd "$build_dir" && cpack -G DEB -B "$work/deb" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack -G DEB"; }
deb=$(ls "$work"/deb/*.deb)
echo "package: $(basename "$deb")"
dpkg-deb -I "$deb" >"$work/deb.info"
depends=$(sed -n 's/^ Depends: //p' "$work/deb.info")
echo "Depends: $depends"
for dependency in libpcl-dev libeigen3-dev libvtk9.1 libpng16-16 libyaml-cpp0.7 libboost-filesystem1.74.0; do
  [[ "$depends" == *"$dependency"* ]] || fail "the package does not depend on $dependency"
done
dpkg-deb -c "$deb" >"$work/deb.contents"
multiarch=usr/lib/x86_64-linux-gnu
for path in ./usr/bin/pcl_cad_track ./$multiarch/libpcl_cad_tracking_core.so.0.1 ./$multiarch/libpcl_cad_tracking_vtk.so.0.1 \
  ./$multiarch/cmake/pcl_cad_tracking/pcl_cad_trackingConfig.cmake ./$multiarch/pkgconfig/pcl_cad_tracking.pc \
  ./$multiarch/pkgconfig/pcl_cad_tracking_core.pc ./usr/include/pcl_cad_tracking-0.1/pcl/cad_tracking/tracker/cad_model_tracker.h \
  ./usr/share/doc/pcl_cad_tracking/README.md ./$multiarch/OpenNI2/Drivers/libpcl_cad_tracking_oni_driver.so.0; do
  grep -q " $path" "$work/deb.contents" || fail "the package lacks $path"
done
# Debian's policy: a package's files are its own. No link may point into another package (OpenNI2's library or its
# drivers, as the first packages did): the driver lies in Debian's drivers folder, where libOpenNI2 finds it.
foreign_links=$(grep '^l' "$work/deb.contents" | grep -v 'libpcl_cad_tracking' || true)
[[ -z "$foreign_links" ]] || fail "the package holds links to other packages' files: $foreign_links"
if grep -q ' ./usr/lib/lib\| ./usr/lib/OpenNI2' "$work/deb.contents"; then
  fail "the package puts libraries outside the multiarch folder: $(grep ' ./usr/lib/lib\| ./usr/lib/OpenNI2' "$work/deb.contents")"
fi
# lintian: every finding left is one docs/PACKAGING.md explains; anything else fails the test. (Not on a sanitizer
# build's package, whose instrumented binaries are not what a release ships.)
if [[ -n $consumer_flags ]]; then
  echo "lintian: not run on a sanitizer build's package"
elif command -v lintian >/dev/null; then
  lintian "$deb" >"$work/lintian.txt" 2>&1 || true
  explained='no-manual-page|link-to-shared-library-in-wrong-package|maintscript-calls-ldconfig|package-name-doesnt-match-sonames|no-copyright-file|no-changelog|bogus-mail-host'
  unexplained=$(grep -E '^[EWX]: ' "$work/lintian.txt" | grep -vE ": ($explained)( |$)" || true)
  [[ -z "$unexplained" ]] || fail "lintian findings that docs/PACKAGING.md does not explain: $unexplained"
  echo "lintian: $(grep -cE '^[EW]: ' "$work/lintian.txt") findings, all of the $(echo "$explained" | tr '|' '\n' | wc -l) kinds docs/PACKAGING.md explains"
else
  echo "lintian: not installed, not run"
fi
dpkg-deb -x "$deb" "$work/debroot"
build_consumer "$work/debroot/usr" "$work/consumer_deb"
build_lean_consumers "$work/debroot/usr" "$work/lean_deb"
echo "package_consumer: ok"
