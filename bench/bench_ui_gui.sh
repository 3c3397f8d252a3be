#!/usr/bin/env bash
# Frame rate of the whole workstation under Xvfb (Mesa llvmpipe), idle and during playback, on the synthetic demo
# (`twinlabel synth --preset smooth --frames 300`) and on the real 1280x720 laparoscopic video of shared/data, for
# one or two executables (e.g. this build against main's), interleaved in the same run. Each figure is frames per
# second of the window itself: two runs of the same scenario that differ only in the number of frames they draw
# (N_SHORT and N_LONG), so that start-up (opening the project, the first decode) cancels out:
#   fps = (N_LONG - N_SHORT) / (t_long - t_short).
# Usage: bench_ui_gui.sh EXE [EXE_REFERENCE] [ROUNDS]   (the medians over ROUNDS are printed; default 3)
set -euo pipefail
SCRIPT_DIR=$(cd "$(dirname "$0")" && pwd)
EXE=$(realpath "$1")
REF=${2:+$(realpath "$2")}
ROUNDS=${3:-3}
if [[ -z "${DISPLAY:-}" && "${TWINLABEL_BENCH_INNER:-}" != 1 ]]; then
  command -v xvfb-run >/dev/null || { echo "bench_ui_gui: xvfb-run not installed"; exit 77; }
  TWINLABEL_BENCH_INNER=1 exec xvfb-run -a -s "-screen 0 1600x1024x24" "$0" "$@"
fi
WORK=$(mktemp -d /tmp/twinlabel_bench_ui_gui.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
export XDG_CONFIG_HOME="$WORK/config"
N_SHORT=${N_SHORT:-40}
N_LONG=${N_LONG:-160}
"$EXE" synth --out demo --preset smooth --frames 300 >/dev/null 2>&1
"$EXE" new demo.twinlabel --video demo/video.mp4 --calib demo/calib.yaml --twin demo/twin/twin.json >/dev/null 2>&1
REAL=${TWINLABEL_REAL_VIDEO:-$SCRIPT_DIR/../../shared/data/lap-video-rvim/endo.mp4}
HAVE_REAL=0
if [[ -f "$REAL" ]]; then
  "$EXE" new real.twinlabel --video "$REAL" --fov 70 --twin demo/twin/twin.json --allow-outside-paths >/dev/null 2>&1
  HAVE_REAL=1
fi
# Idle: the window left alone; playback: Space, then frames drawn while the video plays (it loops or stops at the
# end; 300 frames at 30 fps outlast N_LONG frames at these rates).
printf 'wait %d\nquit\n' "$N_SHORT" > idle_short.script
printf 'wait %d\nquit\n' "$N_LONG" > idle_long.script
printf 'key space\nwait %d\nquit\n' "$N_SHORT" > play_short.script
printf 'key space\nwait %d\nquit\n' "$N_LONG" > play_long.script

seconds() {  # EXE PROJECT SCRIPT
  local start end
  start=$(date +%s.%N)
  timeout 600 "$1" gui "$2" --size 1280x720 --no-vsync --script "$3" >/dev/null 2>&1 || true
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}
fps() {  # EXE PROJECT KIND
  local short long
  short=$(seconds "$1" "$2" "$3_short.script")
  long=$(seconds "$1" "$2" "$3_long.script")
  echo "($N_LONG - $N_SHORT) / ($long - $short)" | bc -l
}
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }

declare -A results
scenarios=("demo.twinlabel idle" "demo.twinlabel play")
[[ $HAVE_REAL == 1 ]] && scenarios+=("real.twinlabel idle" "real.twinlabel play")
exes=("$EXE")
[[ -n "$REF" ]] && exes+=("$REF")
for ((r = 0; r < ROUNDS; ++r)); do
  for s in "${scenarios[@]}"; do
    for e in "${exes[@]}"; do
      read -r project kind <<<"$s"
      results["$e|$s"]+="$(fps "$e" "$project" "$kind") "
    done
  done
done
echo "load: $(uptime | sed 's/.*load average: //')"
for s in "${scenarios[@]}"; do
  line="$(printf '%-22s' "$s")"
  ours=$(median ${results["$EXE|$s"]})
  line+=" $(printf 'this %6.1f fps' "$ours")"
  if [[ -n "$REF" ]]; then
    ref=$(median ${results["$REF|$s"]})
    line+=" $(printf '  reference %6.1f fps  ratio %.2f' "$ref" "$(echo "$ours / $ref" | bc -l)")"
  fi
  echo "$line"
done
