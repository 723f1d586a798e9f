#!/usr/bin/env bash
# Per-frame time of two builds of pcl_cad_track side by side, runs alternating (A, B, A, B, ...), on Castle-simu
# and castel with both renderers, plain and with -overlay and -view. Two figures per run: the tracker's median
# "total" ms per frame (the summary's last line: track() alone), and the whole run's wall time per frame (start-up,
# reading, tracking, the evaluation, overlay images, the viewer, the report), each the median over runs, with the
# ratios B / A. For docs/PERFORMANCE.md.
#   scripts/compare_frame_times.sh BIN_DIR_A BIN_DIR_B [RUNS]      (default 3 runs per build and configuration)
# Starts one Xvfb for all runs when no DISPLAY is set (so that no run pays for starting its own).
set -euo pipefail
bin_a=$1
bin_b=$2
runs=${3:-3}
work=$(mktemp -d "${TMPDIR:-/tmp}/compare_frame_times.XXXXXX")
xvfb_pid=""
cleanup() {
  [[ -n $xvfb_pid ]] && kill "$xvfb_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
if [[ -z ${DISPLAY:-} ]]; then
  Xvfb :97 -screen 0 1280x1024x24 -nolisten tcp >/dev/null 2>&1 &
  xvfb_pid=$!
  export DISPLAY=:97
  sleep 1
fi
configurations=(
  "castle-simu software|-renderer software"
  "castle-simu vtk|-renderer vtk"
  "castel software|-sequence castel -renderer software"
  "castel vtk|-sequence castel -renderer vtk"
  "castle-simu vtk -overlay|-renderer vtk -overlay OVERLAY"
  "castle-simu vtk -view|-renderer vtk -view"
)
run_once() { # output file for "track_ms wall_ms_per_frame", binary arguments...
  local result=$1 log=$work/run.log start end frames
  shift
  start=$(date +%s.%N)
  "$@" -no_auto_init -out "$work/out" >"$log" 2>&1 || { cat "$log" >&2; return 1; }
  end=$(date +%s.%N)
  frames=$(sed -n 's/^frames tracked: [0-9]* of \([0-9]*\).*/\1/p' "$log")
  echo "$(sed -n 's/^time per frame, median ms.*total \([0-9.]*\).*/\1/p' "$log") $(awk -v s="$start" -v e="$end" -v n="$frames" 'BEGIN {print (e - s) * 1000 / n}')" >>"$result"
}
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
printf '%-26s %9s %9s %7s   %9s %9s %7s\n' "configuration" "A track" "B track" "B / A" "A wall" "B wall" "B / A"
for entry in "${configurations[@]}"; do
  name=${entry%%|*}
  args=${entry#*|}
  : >"$work/a.txt"
  : >"$work/b.txt"
  for ((run = 0; run < runs; ++run)); do
    rm -rf "$work/overlay"
    # shellcheck disable=SC2086 # args is a list of options
    run_once "$work/a.txt" "$bin_a/pcl_cad_track" ${args//OVERLAY/$work/overlay}
    rm -rf "$work/overlay"
    # shellcheck disable=SC2086
    run_once "$work/b.txt" "$bin_b/pcl_cad_track" ${args//OVERLAY/$work/overlay}
  done
  a=$(cut -d' ' -f1 "$work/a.txt" | median)
  b=$(cut -d' ' -f1 "$work/b.txt" | median)
  a_wall=$(cut -d' ' -f2 "$work/a.txt" | median)
  b_wall=$(cut -d' ' -f2 "$work/b.txt" | median)
  printf '%-26s %9.2f %9.2f %7.3f   %9.2f %9.2f %7.3f\n' "$name" "$a" "$b" \
    "$(awk -v a="$a" -v b="$b" 'BEGIN {print b / a}')" "$a_wall" "$b_wall" \
    "$(awk -v a="$a_wall" -v b="$b_wall" 'BEGIN {print b / a}')"
done
