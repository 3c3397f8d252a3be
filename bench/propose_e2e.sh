#!/usr/bin/env bash
# Keyframe proposals end to end with a network trained on other synthetic patients (issue 25's held-out goal): ten
# `fast`-preset patients at 192x160 (every frame a keyframe), `twinlabel train --holdout` on the other nine, the
# held-out patient rendered again at 640x512, `propose --every N --no-tracked` from the network's predictions only,
# scored against the exact ground truth by bench/score_proposals.py (start and proposal error per frame).
# usage: bench/propose_e2e.sh TWINLABEL_EXE OUT_DIR
# Environment: PATIENTS (10), HOLDOUT seed (6), FRAMES per patient (200), EPOCHS (25), EVERY (5); about 3 minutes
# here (2 cores), most of it the training.
set -euo pipefail
exe=${1:?twinlabel executable}
out=${2:?output folder}
patients=${PATIENTS:-10}
holdout=${HOLDOUT:-6}
frames=${FRAMES:-200}
epochs=${EPOCHS:-25}
every=${EVERY:-5}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/synth_patients.sh"
synth_patients "$exe" "$out" "$patients" "$frames"
model=$out/model/folds/synthetic-seed-$holdout/pose_net.onnx
if [ ! -f "$model" ]; then
  "$exe" train "${projects[@]}" --out "$out/model" --holdout "synthetic-seed-$holdout" --epochs "$epochs" --size 64 \
    --width 16
fi
big=$out/holdout-640x512
rm -rf "$big"
"$exe" synth --out "$big" --preset fast --seed "$holdout" --frames 120 --size 640x512 --keyframe-every 1000 \
  --threads 1 >/dev/null
start=$(date +%s)
"$exe" propose "$big/project.twinlabel" --model "$model" --every "$every" --no-tracked >/dev/null
echo "propose: $(( $(date +%s) - start )) s"
"$exe" register learned "$big/project.twinlabel" --model "$model" --stride "$every" --out-poses "$big/starts.json" \
  >/dev/null
"$exe" proposals "$big/project.twinlabel" --json >"$big/proposals.json"
/usr/bin/python3 "$here/score_proposals.py" "$big" "$big/proposals.json" "$big/starts.json"
