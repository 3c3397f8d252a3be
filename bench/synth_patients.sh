# Sourced by the training benches (train_lopo.sh, propose_e2e.sh): synth_patients EXE OUT_DIR PATIENTS FRAMES makes
# (or keeps) OUT_DIR/scenes/<seed>/ for seeds 1..PATIENTS, `fast` preset at 192x160 with every frame a keyframe, and
# sets the array `projects` to their project files.
synth_patients() {
  local exe=$1 out=$2 patients=$3 frames=$4 seed scene
  mkdir -p "$out/scenes"
  projects=()
  for seed in $(seq 1 "$patients"); do
    scene=$out/scenes/$seed
    if [ ! -f "$scene/project.twinlabel" ]; then
      "$exe" synth --out "$scene" --preset fast --seed "$seed" --frames "$frames" --size 192x160 --keyframe-every 1 \
        --threads 1 >/dev/null
    fi
    projects+=("$scene/project.twinlabel")
  done
}
