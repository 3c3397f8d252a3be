#!/usr/bin/env bash
# Observed contours in the workstation, driven by scripts of input events (twinlabel gui --script) under Xvfb, each
# result read back through the CLI (`twinlabel contours list --json`, `poses export`) and the audit log:
#   1. draw a contour on frame 1 (C, two clicks, a freehand stroke, Enter), undo it  -> none left, add + undo audited
#   2. draw it again                                                                  -> 9 points, tumour structure
#   3. drag vertex 0, drag vertex 1 and undo that                                     -> only vertex 0 moved
#   4. Delete the vertex under the cursor; Delete another and undo                    -> 8 points, vertex 2 gone
#   5. select the contour by its line, Delete, undo, select, Delete                   -> none left
#   6. the contour error at the ground-truth keyframe 0 (synth --observed-contours)   -> <= 0.5 px
#   7. move the twin 3.6 mm off, Register to contours, Accept                         -> keyframe 0 within 0.3 mm of GT
# Window pixels assume the 1280x1000 window on the 640x512 scene (the image at (378, 44), zoom 1.3613, which the
# first run checks in the log). Usage: gui_contours_test.sh TWINLABEL_EXE [WORK_DIR]. Exit 77 = a tool is missing.
set -euo pipefail
source "$(dirname "$0")/gui_test_lib.sh"
gui_test_init gui_contours "$@"
rm -rf scene config ./*.script ./*.log ./*.json shot*.png
"$EXE" synth --out scene --frames 12 --size 640x512 --fps 30 --keyframe-every 5 --observed-contours >/dev/null 2>&1
P=scene/project.twinlabel

gui() {  # gui NAME: plays NAME.script, log in NAME.log
  timeout 240 "$EXE" gui "$P" --size 1280x1000 --no-vsync --author script --script "$1.script" \
    --screenshot "shot_$1.png" >"$1.log" 2>&1 || fail "the scripted run $1 failed (rc $?): $(tail -3 "$1.log")"
}
contours() { "$EXE" contours list "$P" --frame "$1" --json; }
audit() { sqlite3 "$P" "SELECT action FROM audit_log WHERE author='script' AND action LIKE '%contour%' ORDER BY id;" | tr '\n' ' '; }

DRAW='key home
key right
key c
click 760 339
click 869 339
press 869 448
move 850 448
move 830 448
move 810 448
move 790 448
move 770 448
release 760 448
key return
wait 2'
printf '%s\nkey ctrl+z\nwait 2\nquit\n' "$DRAW" > draw_undo.script
gui draw_undo
grep -q "image at (378.0, 44.0)-(1249.2, 741.0), zoom 1.3613" draw_undo.log ||
  fail "the image is not where the scripts click: $(grep 'image at' draw_undo.log)"
[[ $(contours 1 | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["contours"]))') == 0 ]] ||
  fail "undo of the drawn contour left it in the project"
[[ "$(audit)" == "add_contour undo:add_contour " ]] || fail "audit after draw + undo: $(audit)"

printf '%s\nquit\n' "$DRAW" > draw.script
gui draw
contours 1 > c2.json
python3 - <<'PY' || fail "the drawn contour is not stored as drawn"
import json
c = json.load(open("c2.json"))["contours"]
assert len(c) == 1, c
c = c[0]
print("drawn:", c["structure"], len(c["points"]), "points, closed", c["closed"])
assert c["structure"] == "tumour_exophytic" and c["closed"], c
assert len(c["points"]) == 9, c["points"]
px = lambda x, y: ((x - 378) / 1.3613 - 0.5, (y - 44) / 1.3613 - 0.5)
for got, want in zip(c["points"], [px(760, 339), px(869, 339), px(869, 448), px(850, 448), px(760, 448)][:3]):
    assert abs(got[0] - want[0]) < 0.6 and abs(got[1] - want[1]) < 0.6, (got, want)
PY

cat > edit.script <<'EOF'
key home
key right
key c
key escape
wait 3
drag 760 339 740 320
wait 2
drag 869 339 880 330
wait 2
key ctrl+z
wait 2
quit
EOF
gui edit
contours 1 > c3.json
python3 - <<'PY' || fail "the vertex drags did not edit the contour as they should"
import json
p = json.load(open("c3.json"))["contours"][0]["points"]
px = lambda x, y: ((x - 378) / 1.3613 - 0.5, (y - 44) / 1.3613 - 0.5)
near = lambda a, b: abs(a[0] - b[0]) < 0.6 and abs(a[1] - b[1]) < 0.6
print("vertex 0 now", p[0], "vertex 1", p[1])
assert near(p[0], px(740, 320)), p[0]   # moved
assert near(p[1], px(869, 339)), p[1]   # moved, then undone
PY

cat > vertex.script <<'EOF'
key home
key right
key c
key escape
wait 3
move 869 448
wait 1
key delete
wait 2
move 850 448
wait 1
key delete
wait 2
key ctrl+z
wait 2
quit
EOF
gui vertex
contours 1 > c4.json
python3 - <<'PY' || fail "Delete on a vertex did not remove it as it should"
import json
p = json.load(open("c4.json"))["contours"][0]["points"]
px = lambda x, y: ((x - 378) / 1.3613 - 0.5, (y - 44) / 1.3613 - 0.5)
print(len(p), "points after removing one vertex and undoing the second removal")
assert len(p) == 8, p
assert all(abs(q[0] - px(869, 448)[0]) > 1 or abs(q[1] - px(869, 448)[1]) > 1 for q in p), p
assert any(abs(q[0] - px(850, 448)[0]) < 0.6 for q in p), p
PY

cat > delete.script <<'EOF'
key home
key right
key c
key escape
wait 3
click 805 330
wait 2
key delete
wait 2
key ctrl+z
wait 2
click 805 330
wait 2
key delete
wait 2
quit
EOF
gui delete
[[ $(contours 1 | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["contours"]))') == 0 ]] ||
  fail "the selected contour was not deleted"
AUDIT=$(audit)
echo "audit: $AUDIT"
[[ "$AUDIT" == *"delete_contour undo:delete_contour delete_contour "* ]] || fail "delete / undo not audited: $AUDIT"
[[ "$AUDIT" == *"edit_contour undo:edit_contour"* ]] || fail "vertex edits / undo not audited: $AUDIT"

printf 'key home\nwait 3\nquit\n' > error.script
gui error
LINE=$(grep "contour error at the working pose of frame 0" error.log) || fail "no contour error shown at frame 0"
echo "$LINE"
python3 -c "import re,sys; v=float(re.search(r': ([0-9.]+) px', sys.argv[1]).group(1)); assert v <= 0.5, v" "$LINE" ||
  fail "the contour error at the ground-truth pose is over 0.5 px"

cat > register.script <<'EOF'
key home
wait 2
key alt+right
key alt+right
key alt+right
key alt+up
key alt+up
click 156 59
wait 3
click 81 242
wait 2
wait jobs
wait 3
click 430 717
wait 3
quit
EOF
gui register
"$EXE" poses export "$P" --which keyframes --out keyframes.json >/dev/null
python3 - <<'PY' || fail "the accepted contour registration is not the ground truth"
import json
k = {f["index"]: f for f in json.load(open("keyframes.json"))["frames"]}[0]
g = {f["index"]: f for f in json.load(open("scene/gt.json"))["frames"]}[0]
d = sum((a - b) ** 2 for a, b in zip(k["t"], g["t"])) ** 0.5
print("keyframe 0 after Register to contours + Accept: %.3f mm from GT, source %s" % (d, k.get("source")))
assert d < 0.3, d
assert k.get("source") == "manual", k.get("source")
PY
grep -q "contour error at the working pose of frame 0" register.log || fail "no contour error after the accept"
echo "PASS"
