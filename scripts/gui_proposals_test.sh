#!/usr/bin/env bash
# Keyframe proposals confirmed in the workstation, driven by a script of input events (twinlabel gui --script)
# under Xvfb, each result read back through the CLI (`twinlabel proposals --json`) and the project file:
#   `synth` (keyframes 0, 6) -> `track` -> `propose --frames 2,3,4,8,9` (5 pending, the tracked poses as starts);
#   in the GUI: P (shows the first proposal as the ghost), Enter, Enter, X, Enter, Ctrl+Z
#   -> frames 2, 3 accepted (keyframes, provenance registered_icp), 4 rejected, 8 accepted then undone (pending
#      again), 9 pending; the audit log holds the accepts, the reject and the undo; `info` times the two accepted
#      proposals (seconds per keyframe, from the openings the workstation recorded).
# Usage: gui_proposals_test.sh TWINLABEL_EXE [WORK_DIR]. Exit 77 = a tool is missing.
set -euo pipefail
source "$(dirname "$0")/gui_test_lib.sh"
gui_test_init gui_proposals "$@"
rm -rf scene config ./*.script ./*.log ./*.json shot*.png
"$EXE" synth --out scene --frames 12 --size 320x256 --fps 30 --keyframe-every 6 >/dev/null 2>&1
P=scene/project.twinlabel
"$EXE" track "$P" >/dev/null 2>&1 || fail "track failed"
"$EXE" propose "$P" --frames 2,3,4,8,9 --json > proposed.json 2> propose.log || fail "propose failed: $(tail -2 propose.log)"
python3 -c 'import json; d = json.load(open("proposed.json")); assert len(d["proposals"]) == 5, d["failed"]' ||
  fail "propose did not propose the 5 frames"

cat > accept.script <<'EOF2'
key p
wait 3
key return
wait 3
key return
wait 3
key x
wait 3
key return
wait 3
key ctrl+z
wait 3
quit
EOF2
start=$(date +%s.%N)
timeout 240 "$EXE" gui "$P" --size 1280x1000 --no-vsync --author script --script accept.script \
  --screenshot shot_accept.png > accept.log 2>&1 || fail "the scripted run failed (rc $?): $(tail -3 accept.log)"
end=$(date +%s.%N)
"$EXE" proposals "$P" --json > after.json
python3 - "$start" "$end" <<'PY' || fail "the proposals are not in the states the script left them in"
import json, sys
states = {p["frame"]: p["state"] for p in json.load(open("after.json"))["proposals"]}
print("proposal states:", states)
assert states == {2: "accepted", 3: "accepted", 4: "rejected", 8: "pending", 9: "pending"}, states
print("scripted pass: %.1f s for 3 accepted (1 undone) and 1 rejected proposal" % (float(sys.argv[2]) - float(sys.argv[1])))
PY
keyframes=$(sqlite3 "$P" "SELECT k.frame || ':' || s.name FROM keyframes k JOIN pose_sources s ON s.code = k.source ORDER BY k.frame;" | tr '\n' ' ')
[[ "$keyframes" == "0:imported 2:registered_icp 3:registered_icp 6:imported " ]] || fail "keyframes: $keyframes"
audit=$(sqlite3 "$P" "SELECT action FROM audit_log WHERE author='script' AND action LIKE '%proposal%' AND action <> 'open_proposal' ORDER BY id;" | tr '\n' ' ')
echo "audit: $audit"
[[ "$audit" == "accept_proposal review_proposal accept_proposal review_proposal review_proposal accept_proposal review_proposal undo_review_proposal undo:accept_proposal " ]] ||
  fail "audit: $audit"
# Time per keyframe from the audit log: two proposals accepted by the script (the undone one is no keyframe).
"$EXE" info "$P" --json > info.json
python3 - <<'PY' || fail "info does not time the accepted proposals"
import json
t = json.load(open("info.json"))["keyframe_seconds"]["proposed"]["script"]
print("seconds per proposed keyframe (script):", t)
assert t["count"] == 2 and 0 <= t["median_s"] < 10 and t["p90_s"] >= t["median_s"], t
PY
echo "PASS"
