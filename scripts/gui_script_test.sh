#!/usr/bin/env bash
# A short labelling pass driven by a script of input events (twinlabel gui --script, ui/input_script.h) under Xvfb:
# on a synthetic scene without keyframes, Shift+1 turns the twin to its anterior view and fits it, K sets keyframes
# at the first and last frame, Ctrl+T tracks, the script waits for the job, opens Review, runs the check, accepts the
# first flag, quits; then the project must hold the two keyframes with the anterior rotation, tracked poses between
# them, the check's flags with the first one accepted, an audit trail by the script's author, and `twinlabel export
# --format csv` must write the labelled frames (fewer while flags are open). Nothing here waits on wall-clock time.
# Usage: gui_script_test.sh TWINLABEL_EXE [WORK_DIR]. Exit 77 = a tool is missing (ctest SKIP).
set -euo pipefail
source "$(dirname "$0")/gui_test_lib.sh"
gui_test_init gui_script "$@"
rm -rf scene project.twinlabel* config export export_all poses.json shot.png*
"$EXE" synth --out scene --frames 24 --size 640x512 --fps 30 >/dev/null
"$EXE" new project.twinlabel --video scene/video.mp4 --calib scene/calib.yaml --twin scene/twin/twin.json >/dev/null
cat > pass.script <<'SCRIPT'
wait 3
key shift+1      # anterior view of the twin, fitted at half the image
key k            # keyframe at frame 0
key end
key shift+1
key k            # keyframe at the last frame
key home
key ctrl+t       # track the sequence in the background
wait jobs
wait 2
click 121 36     # the Review section
wait 2
click 44 82      # Run check
wait 3
click 34 252     # Accept the selected (first) flag
wait 3
quit
SCRIPT
# A broken script is refused before any window opens.
printf 'key k\njump 3\n' > broken.script
set +e
"$EXE" gui project.twinlabel --script broken.script 2> broken.err
rc=$?
set -e
[[ $rc == 2 ]] && grep -q "script line 2" broken.err || fail "a broken script gave rc $rc: $(cat broken.err)"

timeout 240 "$EXE" gui project.twinlabel --size 1280x1000 --no-vsync --author script --script pass.script \
  --screenshot shot.png || fail "the scripted run failed or timed out (rc $?)"
[[ -f shot.png ]] || fail "no screenshot at the end of the script"

"$EXE" poses export project.twinlabel --which keyframes --out keyframes.json >/dev/null
"$EXE" poses export project.twinlabel --which tracked --out tracked.json >/dev/null
python3 - <<'PY' || fail "the project does not hold what the script did"
import json
k = json.load(open("keyframes.json"))["frames"]
t = json.load(open("tracked.json"))["frames"]
frames = sorted(f["index"] for f in k)
print("keyframes at", frames, "; tracked frames:", len(t))
assert frames == [0, 23], frames
# Both keyframes hold the same (anterior preset) rotation, fitted the same way: the same pose.
assert max(abs(a - b) for a, b in zip(k[0]["R"], k[1]["R"])) < 1e-9
assert max(abs(a - b) for a, b in zip(k[0]["t"], k[1]["t"])) < 1e-6
# The anterior view of the synthetic twin (its prototype frame: superior +x, anterior -z): the camera looks along
# +z with superior up, so R maps x to -y, y to x, z to z.
assert max(abs(a - b) for a, b in zip(k[0]["R"], [0, 1, 0, -1, 0, 0, 0, 0, 1])) < 1e-9, k[0]["R"]
assert len(t) >= 10, len(t)
PY
AUDIT=$(sqlite3 project.twinlabel "SELECT count(*) FROM audit_log WHERE author='script';")
echo "audit rows by the script's author: $AUDIT"
[[ $AUDIT -ge 2 ]] || fail "the keyframes were not written through the store by the script's author"
# The anterior preset is not the true pose, so the check flags the keyframes; the first flag was accepted.
FLAGS=$(sqlite3 project.twinlabel "SELECT count(*) FROM anomalies;")
ACCEPTED=$(sqlite3 project.twinlabel "SELECT count(*) FROM anomalies WHERE review='accepted' AND author='script';")
REVIEWS=$(sqlite3 project.twinlabel "SELECT count(*) FROM audit_log WHERE author='script' AND action='review_anomaly';")
echo "flags: $FLAGS, accepted: $ACCEPTED, review audit rows: $REVIEWS"
[[ $FLAGS -ge 1 && $ACCEPTED == 1 && $REVIEWS == 1 ]] || fail "Run check + Accept did not leave one accepted flag"
"$EXE" export project.twinlabel --format csv --out export >/dev/null
"$EXE" export project.twinlabel --format csv --include-flagged --out export_all >/dev/null
ROWS=$(find export -name '*.csv' -exec cat {} + | wc -l)
ALL=$(find export_all -name '*.csv' -exec cat {} + | wc -l)
echo "csv export: $ROWS lines ($ALL with the open flags' frames)"
[[ $ALL -ge 3 ]] || fail "the export wrote no labelled frames"
[[ $ROWS -lt $ALL ]] || fail "the open flags did not keep their frames out of the default export"
echo "PASS"
