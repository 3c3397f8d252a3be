#!/usr/bin/env bash
# End-to-end test of the workstation: makes a synthetic project, drives the real window with xdotool under Xvfb
# (scrub, step, drag to rotate, K keyframe, undo, redo, quit), then checks the store (keyframe present with the
# dragged pose) and the screenshot (overlay pixels on the displayed frame).
# Usage: gui_smoke.sh TWINLABEL_EXE [WORK_DIR]. Re-executes itself under xvfb-run when there is no display.
set -euo pipefail
EXE=$(realpath "$1")
WORK=${2:-$(mktemp -d /tmp/twinlabel_gui_smoke.XXXXXX)}
if [[ -z "${DISPLAY:-}" || "${TWINLABEL_SMOKE_OWN_XVFB:-}" == 1 ]]; then
  if [[ "${TWINLABEL_SMOKE_INNER:-}" != 1 ]]; then
    TWINLABEL_SMOKE_INNER=1 exec xvfb-run -a -s "-screen 0 1280x1024x24" "$0" "$@"
  fi
fi
for tool in xdotool sqlite3 convert compare; do
  command -v $tool >/dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
mkdir -p "$WORK"
cd "$WORK"
rm -rf scene shot*.png
export XDG_CONFIG_HOME="$WORK/config"
"$EXE" synth --out scene --frames 40 --size 640x512 --fps 30 --keyframe-every 10 >/dev/null
PROJECT=scene/project.twinlabel
[[ -f $PROJECT ]] || { echo "FAIL: synth made no project"; exit 1; }

# A reference screenshot with the overlay: the app quits by itself after 40 frames.
"$EXE" gui "$PROJECT" --size 1280x1000 --frames 40 --no-vsync --screenshot shot_ref.png

"$EXE" gui "$PROJECT" --size 1280x1000 --no-vsync --author smoke --screenshot shot.png &
PID=$!
trap 'kill $PID 2>/dev/null || true' EXIT
WID=""
for _ in $(seq 1 100); do
  WID=$(xdotool search --name '^twinlabel$' 2>/dev/null | head -1 || true)
  [[ -n $WID ]] && break
  sleep 0.2
done
[[ -n $WID ]] || { echo "FAIL: no window"; exit 1; }
sleep 2
xdotool windowfocus --sync "$WID" 2>/dev/null || true
eval "$(xdotool getwindowgeometry --shell "$WID")"
key() { xdotool key --window "$WID" "$@"; sleep 0.4; }
# Scrub: Home, three steps, +10 (frame 13), one back and forth.
key Home
key Right Right Right
key shift+Right
key Left
key Right
# Drag to rotate in the viewport (left panel is 330 px wide; the viewport fills the rest of the upper part).
CX=$((X + 330 + (WIDTH - 330) / 2))
CY=$((Y + 320))
xdotool mousemove "$CX" "$CY"; sleep 0.3
xdotool mousedown 1; sleep 0.2
for i in $(seq 1 12); do xdotool mousemove $((CX + i * 10)) $((CY + i * 4)); sleep 0.05; done
sleep 0.2
xdotool mouseup 1; sleep 0.5
key k
key ctrl+z
key ctrl+shift+z
sleep 0.5
key ctrl+q
wait $PID || { echo "FAIL: gui exited with an error"; exit 1; }
trap - EXIT

# Store: a manual keyframe at frame 13 by "smoke", rotated away from keyframe 10 (what frame 13 showed first).
ROW=$(sqlite3 "$PROJECT" "SELECT qw,qx,qy,qz FROM keyframes WHERE frame=13 AND author='smoke' AND source=0;")
[[ -n $ROW ]] || { echo "FAIL: no keyframe at frame 13"; sqlite3 "$PROJECT" "SELECT frame,author FROM keyframes;"; exit 1; }
REF=$(sqlite3 "$PROJECT" "SELECT qw,qx,qy,qz FROM keyframes WHERE frame=10;")
ANGLE=$(python3 - "$ROW" "$REF" <<'PY'
import math, sys
a = [float(v) for v in sys.argv[1].split('|')]; b = [float(v) for v in sys.argv[2].split('|')]
d = abs(sum(x * y for x, y in zip(a, b)))
print("%.2f" % math.degrees(2 * math.acos(min(1.0, d))))
PY
)
echo "keyframe 13 rotated by $ANGLE deg from keyframe 10"
python3 -c "import sys; sys.exit(0 if float('$ANGLE') > 3.0 else 1)" || { echo "FAIL: the drag did not rotate"; exit 1; }
UNDO=$(sqlite3 "$PROJECT" "SELECT count(*) FROM audit_log WHERE action LIKE 'undo%';" 2>/dev/null || echo "?")
echo "undo audit rows: $UNDO"

# Screenshot: the overlay (orange/red twin colours blended over the frame) must cover part of the viewport.
[[ -f shot.png && -f shot_ref.png ]] || { echo "FAIL: no screenshot"; exit 1; }
SIZE=$(identify -format "%wx%h" shot.png)
echo "screenshot $SIZE"
# Overlay pixels: the reference run again without the overlay would be ideal; instead compare the viewport of the
# screenshot with the decoded frame 13 is not possible here, so we count strongly saturated pixels in the viewport.
SAT=$(convert shot.png -crop "$((1280 - 335))x640+335+45" +repage -colorspace HSL -channel G -separate \
      -threshold 55% -format "%[fx:mean]" info:)
echo "saturated fraction in the viewport: $SAT"
python3 -c "import sys; sys.exit(0 if float('$SAT') > 0.01 else 1)" || { echo "FAIL: no overlay in the viewport"; exit 1; }
echo "PASS"
