#!/usr/bin/env bash
# Leave-one-patient-out with `twinlabel train` on synthetic patients: the held-out goal of issue 24 (vertex error
# <= 0.4 x the mean-pose baseline), larger than the ctest (tests/app/train_cli_test.cpp) and too slow for it.
# usage: bench/train_lopo.sh TWINLABEL_EXE OUT_DIR
# Environment: PATIENTS (6), FRAMES per patient (120), SIZE of the export (64), EPOCHS (15), WIDTH (16).
# Writes OUT_DIR/scenes/<seed>/ (synth) and OUT_DIR/model/ (train output: table1.md, train_report.json, folds/).
set -euo pipefail
exe=${1:?twinlabel executable}
out=${2:?output folder}
patients=${PATIENTS:-6}
frames=${FRAMES:-120}
size=${SIZE:-64}
epochs=${EPOCHS:-15}
width=${WIDTH:-16}
source "$(dirname "$0")/synth_patients.sh"
synth_patients "$exe" "$out" "$patients" "$frames"
start=$(date +%s)
"$exe" train "${projects[@]}" --out "$out/model" --lopo --epochs "$epochs" --size "$size" --width "$width"
echo "train --lopo: $patients patients x $frames frames, size $size, $epochs epochs, width $width:" \
  "$(( $(date +%s) - start )) s"
