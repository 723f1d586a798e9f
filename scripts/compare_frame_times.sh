#!/usr/bin/env bash
# Per-frame time of two builds of pcl_cad_track side by side, runs alternating (A, B, A, B, ...), on Castle-simu
# and castel with both renderers, plain and with -overlay and -view: the median over runs of each run's median
# "total" ms per frame (the summary's last line), and the ratio B / A. For docs/PERFORMANCE.md.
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
total_ms() { # binary arguments...
  local log=$work/run.log
  "$@" -no_auto_init -out "$work/out" >"$log" 2>&1 || { cat "$log" >&2; return 1; }
  sed -n 's/^time per frame, median ms.*total \([0-9.]*\).*/\1/p' "$log"
}
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
printf '%-28s %12s %12s %8s\n' "configuration" "A ms/frame" "B ms/frame" "B / A"
for entry in "${configurations[@]}"; do
  name=${entry%%|*}
  args=${entry#*|}
  : >"$work/a.txt"
  : >"$work/b.txt"
  for ((run = 0; run < runs; ++run)); do
    rm -rf "$work/overlay"
    # shellcheck disable=SC2086 # args is a list of options
    total_ms "$bin_a/pcl_cad_track" ${args//OVERLAY/$work/overlay} >>"$work/a.txt"
    rm -rf "$work/overlay"
    # shellcheck disable=SC2086
    total_ms "$bin_b/pcl_cad_track" ${args//OVERLAY/$work/overlay} >>"$work/b.txt"
  done
  a=$(median <"$work/a.txt")
  b=$(median <"$work/b.txt")
  printf '%-28s %12.2f %12.2f %8.3f\n' "$name" "$a" "$b" "$(awk -v a="$a" -v b="$b" 'BEGIN {print b / a}')"
done
