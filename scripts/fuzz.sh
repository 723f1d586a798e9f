#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan, library instrumented) and runs each for a fixed
# budget, one after the other, one job each; then prints a table of executions, speed, findings, peak RSS and the
# inputs whose VTK or PCL parser crashed or hung in its child process (contained: InputErrors, not findings).
#
#   scripts/fuzz.sh [BUILD_DIR] [TARGET...]
#
#   BUILD_DIR     the build tree to configure and build (default: ../build_fuzz beside the repository); an existing
#                 tree is reused, so a second run only rebuilds what changed
#   TARGET...     which targets to run (default: all, the list below)
#
# Environment:
#   FUZZ_SECONDS       budget per target in seconds (default 600)
#   FUZZ_BUILD_JOBS    ninja -j (default 2)
#   FUZZ_NO_BUILD=1    skip configure and build (use the binaries in BUILD_DIR/bin as they are)
#   FUZZ_MAX_RESTARTS  restarts of a target after a finding, until its budget is used (default 3)
#   FUZZ_DETECT_LEAKS  1 to report leaks as findings (default 0: VTK and PCL keep process-lifetime caches)
#
# Per target, under fuzz/ (ignored by git, see fuzz/.gitignore):
#   results/<target>.log        libFuzzer's output of this run (overwritten; restarts after a finding appended)
#   results/child_reports/<target>/  the targets' working folder: sanitizer reports of contained child processes
#   results/corpus/<target>/    the growing working corpus (kept between runs; the committed seeds in
#                               corpus/<target>/ are read, never written)
#   artifacts/<target>/         crash-*, timeout-*, oom-*, leak-* reproducers (kept between runs); a run counts
#                               only the ones it wrote
# Reproduce a finding: BUILD_DIR/bin/<target> fuzz/artifacts/<target>/crash-...
# Exit status: 0 when every target ran and found nothing, 1 when some target had findings, 2 for build / setup
# failures.
set -u -o pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$(dirname "$repo")/build_fuzz}"
[ $# -gt 0 ] && shift
seconds="${FUZZ_SECONDS:-600}"
jobs="${FUZZ_BUILD_JOBS:-2}"
max_restarts="${FUZZ_MAX_RESTARTS:-3}"
detect_leaks="${FUZZ_DETECT_LEAKS:-0}"
fuzz_dir="$repo/fuzz"
results="$fuzz_dir/results"
artifacts="$fuzz_dir/artifacts"
visp="/usr/share/visp-images-data/ViSP-images"

# target:max_len (bytes). Lengths fit the largest committed seed with room to grow; formats whose readers are
# slow per byte (VRML, VTP through VTK's XML stack) are not given more than they need.
all_targets=(
  fuzz_cad_ply:16384 fuzz_cad_obj:8192 fuzz_cad_stl:8192 fuzz_cad_vtk:8192 fuzz_cad_vtp:16384 fuzz_cad_wrl:16384
  fuzz_cad_cao:8192
  fuzz_depth_pcd:8192 fuzz_depth_png:8192 fuzz_depth_bin:4096 fuzz_depth_oni:8192
  fuzz_intrinsics_yaml:8192 fuzz_intrinsics_xml:8192 fuzz_intrinsics_json:8192 fuzz_intrinsics_txt:16384
  fuzz_pose_text:1024 fuzz_tum_sequence:4096 fuzz_visp_sequence:4096
)

die() {
  echo "fuzz.sh: $*" >&2
  exit 2
}

case "$seconds" in '' | *[!0-9]*) die "FUZZ_SECONDS must be a whole number of seconds, got '$seconds'" ;; esac
command -v clang++ > /dev/null || die "clang++ not found (Debian: apt-get install clang libclang-rt-14-dev)"
command -v ninja > /dev/null || die "ninja not found"

# Which targets to run, with their max_len.
selected=()
if [ $# -eq 0 ]; then
  selected=("${all_targets[@]}")
else
  for want in "$@"; do
    found=""
    for entry in "${all_targets[@]}"; do
      [ "${entry%%:*}" = "$want" ] && found="$entry"
    done
    [ -n "$found" ] || die "unknown target '$want' (known: $(printf '%s ' "${all_targets[@]%%:*}"))"
    selected+=("$found")
  done
fi
names=("${selected[@]%%:*}")

# --- Configure and build -------------------------------------------------------------------------------------------
if [ "${FUZZ_NO_BUILD:-0}" != 1 ]; then
  mkdir -p "$build_dir" || die "cannot create $build_dir"
  if [ ! -f "$build_dir/build.ninja" ]; then
    echo "== configuring $build_dir (clang, -DPCL_CAD_TRACKING_FUZZ=ON)"
    CC=clang CXX=clang++ cmake -S "$repo" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DPCL_CAD_TRACKING_FUZZ=ON > "$build_dir/fuzz_configure.log" 2>&1 ||
      die "configure failed, see $build_dir/fuzz_configure.log"
  fi
  echo "== building ${names[*]} in $build_dir (ninja -j$jobs)"
  if ! ninja -C "$build_dir" -j"$jobs" "${names[@]}" > "$build_dir/fuzz_build.log" 2>&1; then
    tail -n 40 "$build_dir/fuzz_build.log" >&2
    die "build failed, see $build_dir/fuzz_build.log"
  fi
fi
build_dir=$(cd "$build_dir" && pwd) || die "cannot enter $build_dir" # absolute: targets run from other folders
for name in "${names[@]}"; do
  [ -x "$build_dir/bin/$name" ] || die "$build_dir/bin/$name is missing (build it, or drop FUZZ_NO_BUILD)"
done

# --- Run -------------------------------------------------------------------------------------------------------------
mkdir -p "$results" "$artifacts" || die "cannot create $results"
symbolizer="$(command -v llvm-symbolizer || command -v llvm-symbolizer-14 || true)"
export ASAN_OPTIONS="detect_leaks=$detect_leaks:symbolize=1:abort_on_error=0:handle_abort=1:allocator_may_return_null=0${symbolizer:+:external_symbolizer_path=$symbolizer}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:symbolize=1${symbolizer:+:external_symbolizer_path=$symbolizer}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-}"
# VTK's VRML importer and the VTK readers never render; keep them from looking for a display.
unset DISPLAY

# Extra seeds read at run time from system folders (too many or too large to commit), per target.
system_seeds() {
  local name="$1" dir="$2"
  rm -rf "$dir"
  mkdir -p "$dir"
  case "$name" in
    fuzz_cad_cao) [ -d "$visp" ] && find "$visp" -name '*.cao' -size -16k -exec cp -t "$dir" {} + 2> /dev/null ;;
    fuzz_cad_wrl) [ -d "$visp" ] && find "$visp" -name '*.wrl' -size -16k -exec cp -t "$dir" {} + 2> /dev/null ;;
    fuzz_intrinsics_xml) [ -d "$visp" ] && find "$visp" -name '*.xml' -size -8k -exec cp -t "$dir" {} + 2> /dev/null ;;
  esac
  true
}

# "key: value" of libFuzzer's -print_final_stats lines, summed or maxed over restarts by the caller.
final_stat() { grep -a "^stat::$2:" "$1" | awk '{print $2}'; }

rows=()
any_findings=0
for entry in "${selected[@]}"; do
  name="${entry%%:*}"
  max_len="${entry##*:}"
  log="$results/$name.log"
  work_corpus="$results/corpus/$name"
  extra="$results/system_seeds/$name"
  target_artifacts="$artifacts/$name"
  scratch="$results/tmp/$name"
  mkdir -p "$work_corpus" "$target_artifacts"
  rm -rf "$scratch" && mkdir -p "$scratch"
  system_seeds "$name" "$extra"
  seeds="$fuzz_dir/corpus/$name"
  [ -d "$seeds" ] || echo "fuzz.sh: warning: no committed seeds in $seeds" >&2
  marker="$results/.$name.start"
  : > "$marker"
  : > "$log"
  echo "== $name: ${seconds}s, -max_len=$max_len, log $log"

  # Inputs another project's parser crashed or hung on in its child process (src/common/isolated_reader.h): the
  # library turned them into InputErrors, so they are no finding; fuzz_common.cpp appends each run's count here.
  contained_file="$results/.$name.contained"
  rm -f "$contained_file"
  child_reports="$results/child_reports/$name"
  rm -rf "$child_reports" && mkdir -p "$child_reports"
  start=$(date +%s)
  restarts=0
  execs=0
  peak_rss=0
  status="ok"
  while :; do
    now=$(date +%s)
    left=$((seconds - (now - start)))
    [ "$left" -ge 1 ] || break
    one_log="$results/.$name.run.log"
    # -close_fd_mask=3: VTK, PCL and yaml-cpp chatter on stdout / stderr for every bad input; libFuzzer and the
    # sanitizers keep their own copy of stderr, so reports still reach the log.
    # Run from results/child_reports/<target>/: a sanitizer report a contained child still writes (its stderr is
    # closed, so it goes to a .<pid> file in the working folder) lands there, not in the repository.
    ( cd "$child_reports" && FUZZ_CONTAINED_FILE="$contained_file" TMPDIR="$scratch" \
      timeout --kill-after=30 $((left + 60)) "$build_dir/bin/$name" \
      -max_total_time="$left" -timeout=5 -rss_limit_mb=1024 -max_len="$max_len" \
      -print_final_stats=1 -close_fd_mask=3 -artifact_prefix="$target_artifacts/" \
      "$work_corpus" $( [ -d "$seeds" ] && printf "%s" "$seeds") "$extra" > "$one_log" 2>&1 )
    rc=$?
    cat "$one_log" >> "$log"
    n=$(final_stat "$one_log" number_of_executed_units | tail -n 1)
    r=$(final_stat "$one_log" peak_rss_mb | tail -n 1)
    execs=$((execs + ${n:-0}))
    [ "${r:-0}" -gt "$peak_rss" ] && peak_rss=${r:-0}
    if [ "$rc" -eq 0 ]; then
      break
    fi
    if ! grep -aq -e '^==[0-9]*==' -e 'ERROR: libFuzzer' -e 'SUMMARY: ' -e 'runtime error:' "$one_log"; then
      status="error rc=$rc"
      echo "fuzz.sh: $name exited with $rc without a sanitizer or libFuzzer report; see $log" >&2
      break
    fi
    status="findings"
    restarts=$((restarts + 1))
    if [ "$restarts" -gt "$max_restarts" ]; then
      break
    fi
    echo "   finding (rc $rc), restarting ($restarts/$max_restarts)"
  done
  rm -f "$results/.$name.run.log"
  elapsed=$(($(date +%s) - start))
  count() { find "$target_artifacts" -maxdepth 1 -type f -name "$1-*" -newer "$marker" | wc -l; }
  crashes=$(count crash)
  timeouts=$(count timeout)
  ooms=$(count oom)
  leaks=$(count leak)
  [ $((crashes + timeouts + ooms + leaks)) -gt 0 ] && status="findings" && any_findings=1
  [ "$status" != ok ] && [ "$status" != findings ] && any_findings=1
  rate=$((elapsed > 0 ? execs / elapsed : 0))
  contained=$(awk '{ n += $1 } END { print n + 0 }' "$contained_file" 2> /dev/null || echo 0)
  rows+=("$(printf '%-22s %7s %11s %8s %7s %8s %5s %5s %8s %9s  %s' "$name" "$elapsed" "$execs" "$rate" "$crashes" \
    "$timeouts" "$ooms" "$leaks" "$peak_rss" "$contained" "$status")")
  rm -rf "$scratch" "$marker" "$contained_file"
done

echo
printf '%-22s %7s %11s %8s %7s %8s %5s %5s %8s %9s  %s\n' target seconds executions exec/s crashes timeouts ooms \
  leaks rss_MB contained status
printf '%s\n' "${rows[@]}"
echo
echo "logs: $results/<target>.log; reproducers: $artifacts/<target>/ (run: $build_dir/bin/<target> FILE)"
exit $any_findings
