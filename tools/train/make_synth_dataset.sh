#!/usr/bin/env bash
# Renders the synthetic training patients (one per seed) and exports each as a regression-format dataset.
# usage: tools/train/make_synth_dataset.sh TWINLABEL_EXE OUT_DIR
# Writes OUT_DIR/scenes/<preset>-<seed>/ (synth output) and OUT_DIR/export/<preset>-<seed>/ (regression export).
set -euo pipefail
exe=${1:?twinlabel executable}
out=${2:?output folder}
frames=${FRAMES:-300}
size=${SIZE:-96}
mkdir -p "$out/scenes" "$out/export"
for spec in fast:1 fast:2 fast:3 fast:4 fast:5 fast:6 fast:7 fast:8 smooth:9 smooth:10 occlusion:11 occlusion:12; do
  preset=${spec%%:*}
  seed=${spec##*:}
  name=$preset-$seed
  if [ ! -f "$out/export/$name/manifest.json" ]; then
    nice -n 10 "$exe" synth --out "$out/scenes/$name" --preset "$preset" --seed "$seed" --frames "$frames" \
      --size 192x160 --keyframe-every 1 --threads 1 >/dev/null
    nice -n 10 "$exe" export "$out/scenes/$name/project.twinlabel" --format regression --out "$out/export/$name" \
      --size "$size" --image-format png --threads 1 >/dev/null
  fi
  echo "$name done"
done
