#!/usr/bin/env bash
# End-to-end test of the workstation: makes a synthetic project, drives the real window with X events under Xvfb
# (scrub, step, drag to rotate, K keyframe, undo, redo, quit), then checks the store (keyframe present with the
# dragged pose, undo and redo written through the store) and screenshots: the overlay pixels (screenshot with
# overlay minus screenshot without) must coincide with the CPU rasterizer's mask of the twin placed where the GUI
# says the image lies.
# Usage: gui_smoke.sh TWINLABEL_EXE [WORK_DIR]. Re-executes itself under xvfb-run when there is no display (or
# when TWINLABEL_SMOKE_OWN_XVFB=1). Exit 77 = a tool is missing (ctest SKIP).
set -euo pipefail
EXE=$(realpath "$1")
WORK=${2:-$(mktemp -d /tmp/twinlabel_gui_smoke.XXXXXX)}
if [[ -z "${DISPLAY:-}" || "${TWINLABEL_SMOKE_OWN_XVFB:-}" == 1 ]]; then
  if [[ "${TWINLABEL_SMOKE_INNER:-}" != 1 ]]; then
    command -v xvfb-run >/dev/null || { echo "SKIP: xvfb-run not installed"; exit 77; }
    TWINLABEL_SMOKE_INNER=1 exec xvfb-run -a -s "-screen 0 1280x1024x24" "$0" "$EXE" "$WORK"
  fi
fi
for tool in xdotool sqlite3 convert identify python3; do
  command -v $tool >/dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
fail() { echo "FAIL: $*"; exit 1; }
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {}, {'d': d}))" "$@"; }
mkdir -p "$WORK"
cd "$WORK"
rm -rf scene shot*.png* config
export XDG_CONFIG_HOME="$WORK/config"
T0=$SECONDS
"$EXE" synth --out scene --frames 40 --size 640x512 --fps 30 --keyframe-every 10 >/dev/null
PROJECT=scene/project.twinlabel
[[ -f $PROJECT ]] || fail "synth made no project"
SIZE=(--size 1280x1000 --no-vsync)

# Reference run (quits by itself): where the image and the twin lie on screen, to aim the drag at the twin.
"$EXE" gui "$PROJECT" "${SIZE[@]}" --frames 20 --screenshot shot_ref.png
[[ -f shot_ref.png.json && -f shot_ref.png.mask.png ]] || fail "no screenshot info from the reference run"
read -r RX0 RY0 RX1 RY1 < <(json shot_ref.png.json "' '.join(str(int(v)) for v in d['image_rect'])")
read -r IW IH < <(json shot_ref.png.json "' '.join(str(v) for v in d['image_size'])")
# Bounding box of the twin in the image (mask), its centre mapped to the screen.
read -r BW BH BX BY < <(convert shot_ref.png.mask.png -trim -format "%w %h %X %Y\n" info: | tr -d '+')
DRAG_X=$(( RX0 + (BX + BW / 2) * (RX1 - RX0) / IW ))
DRAG_Y=$(( RY0 + (BY + BH / 2) * (RY1 - RY0) / IH ))
echo "image on screen: $RX0,$RY0-$RX1,$RY1; twin centre at $DRAG_X,$DRAG_Y"

"$EXE" gui "$PROJECT" "${SIZE[@]}" --author smoke --screenshot shot.png &
PID=$!
trap 'kill $PID 2>/dev/null || true' EXIT
WID=$(timeout 30 xdotool search --sync --onlyvisible --name '^twinlabel$' | head -1) || true
[[ -n $WID ]] || fail "no window named twinlabel"
eval "$(xdotool getwindowgeometry --shell "$WID")"  # X, Y, WIDTH, HEIGHT
echo "window $WID at $X,$Y size ${WIDTH}x$HEIGHT"
# No window manager under Xvfb: give the window the input focus, then send real (XTEST) events to it.
# Without a window manager focus may fail; the window then has the input focus by default.
xdotool windowfocus "$WID" 2>/dev/null || true
# The events are sent as fast as xdotool goes, with no waiting for frames: the workstation queues its input and
# hands it to ImGui a frame at a time (ui/input_trickle.h), so a tap shorter than one slow software-rendered frame
# is still seen, and nothing here depends on how fast the machine renders.
key() { xdotool key --delay 20 "$@"; }
# Scrub: Home, three steps, +10 (frame 13), one back and forth.
key Home
key Right Right Right
key shift+Right
key Left
key Right
# Drag to rotate: left button from the twin's centre, 48 px right and 24 px down, in small steps (a drag across the
# twin turns it ~180 degrees, so this is a turn of some 20-30 degrees).
SX=$((X + DRAG_X)); SY=$((Y + DRAG_Y))
xdotool mousemove "$SX" "$SY"
xdotool mousedown 1
for i in $(seq 1 12); do xdotool mousemove $((SX + i * 4)) $((SY + i * 2)); done
xdotool mouseup 1
xdotool mousemove $((X + 5)) $((Y + HEIGHT - 5))  # off the viewport
key k
key ctrl+z
key ctrl+shift+z
key ctrl+q
for _ in $(seq 1 600); do kill -0 $PID 2>/dev/null || break; sleep 0.2; done  # up to 2 min: the queue drains a frame at a time
kill -0 $PID 2>/dev/null && fail "the window ignored Ctrl+Q (keyboard events not delivered?)"
wait $PID || fail "gui exited with an error"
trap - EXIT
echo "interactive run done after $((SECONDS - T0)) s"

# Store: a manual keyframe at frame 13 by "smoke", rotated away from keyframe 10 (what frame 13 showed first).
ROW=$(sqlite3 "$PROJECT" "SELECT qw,qx,qy,qz,tx,ty,tz FROM keyframes WHERE frame=13 AND author='smoke' AND source=0;")
[[ -n $ROW ]] || { sqlite3 "$PROJECT" "SELECT frame,author,source FROM keyframes;"; fail "no keyframe at frame 13"; }
REF=$(sqlite3 "$PROJECT" "SELECT qw,qx,qy,qz,tx,ty,tz FROM keyframes WHERE frame=10;")
SHOWN=$(json shot.png.json "'|'.join(str(v) for v in d['cam_from_twin']['q_wxyz'] + d['cam_from_twin']['t'])")
[[ $(json shot.png.json "d['frame']") == 13 ]] || fail "the window was not at frame 13 when it quit"
python3 - "$ROW" "$REF" "$SHOWN" <<'PY' || fail "the keyframe does not hold the dragged pose"
import math, sys
k, r, s = ([float(v) for v in a.split('|')] for a in sys.argv[1:4])
angle = lambda a, b: math.degrees(2 * math.acos(min(1.0, abs(sum(x * y for x, y in zip(a[:4], b[:4]))))))
print("keyframe 13: rotated %.2f deg from keyframe 10; differs from the shown pose by %.2g deg, %.2g mm"
      % (angle(k, r), angle(k, s), math.dist(k[4:], s[4:])))
# The shown pose is printed with 9 decimals: compare quaternion components (acos near 1 amplifies rounding).
same_q = min(max(abs(a - b) for a, b in zip(k[:4], s[:4])), max(abs(a + b) for a, b in zip(k[:4], s[:4]))) < 1e-8
sys.exit(0 if angle(k, r) > 3.0 and same_q and math.dist(k[4:], s[4:]) < 1e-3 else 1)
PY
# The keyframe was added, removed (undo) and added again (redo), each through the store.
ADDS=$(sqlite3 "$PROJECT" "SELECT count(*) FROM audit_log WHERE author='smoke' AND target LIKE '%13%' AND before_json='null';")
REMOVES=$(sqlite3 "$PROJECT" "SELECT count(*) FROM audit_log WHERE author='smoke' AND target LIKE '%13%' AND after_json='null';")
echo "audit: $ADDS keyframe writes from nothing, $REMOVES removals at frame 13"
[[ $ADDS -ge 2 && $REMOVES -ge 1 ]] || fail "undo/redo did not go through the store"

# Screenshots: reopening restores frame 13 and the view; once with the overlay, once without.
"$EXE" gui "$PROJECT" "${SIZE[@]}" --frames 20 --screenshot shot_on.png
"$EXE" gui "$PROJECT" "${SIZE[@]}" --frames 20 --hide-overlay --screenshot shot_off.png
[[ $(json shot_on.png.json "d['frame']") == 13 ]] || fail "reopening did not restore frame 13"
RECT=$(json shot_on.png.json "d['image_rect']")
[[ "$RECT" == "$(json shot_off.png.json "d['image_rect']")" ]] || fail "the two screenshots differ in layout"
read -r X0 Y0 X1 Y1 < <(json shot_on.png.json "' '.join(str(int(round(v))) for v in d['image_rect'])")
read -r SW SH < <(identify -format "%w %h\n" shot_on.png)
# Overlay pixels: where the two screenshots differ, restricted to the image.
convert shot_on.png shot_off.png -compose difference -composite -colorspace gray -threshold 4% \
  \( -size "${SW}x${SH}" xc:black -fill white -draw "rectangle $X0,$Y0 $((X1 - 1)),$((Y1 - 1))" \) \
  -compose multiply -composite overlay_px.png
# The CPU rasterizer's mask, scaled into the image rectangle.
convert -size "${SW}x${SH}" xc:black \( shot_on.png.mask.png -filter point -resize "$((X1 - X0))x$((Y1 - Y0))!" \) \
  -geometry "+$X0+$Y0" -compose over -composite -threshold 50% expected_px.png
INTER=$(convert overlay_px.png expected_px.png -compose multiply -composite -format "%[fx:mean*w*h]" info:)
UNION=$(convert overlay_px.png expected_px.png -compose lighten -composite -format "%[fx:mean*w*h]" info:)
EXPECTED=$(convert expected_px.png -format "%[fx:mean*w*h]" info:)
python3 - "$INTER" "$UNION" "$EXPECTED" <<'PY' || fail "the overlay does not sit where the twin projects"
import sys
inter, union, expected = (float(v) for v in sys.argv[1:4])
iou = inter / union if union else 0.0
print("overlay vs CPU mask on screen: %d expected px, IoU %.3f" % (expected, iou))
sys.exit(0 if expected > 2000 and iou > 0.9 else 1)
PY
echo "PASS ($((SECONDS - T0)) s)"
