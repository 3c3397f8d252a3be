#!/usr/bin/env bash
# Installs exactly the Debian 12 packages that twinlabel's build, tests and demo need. Idempotent: does
# nothing when every package is already installed. clang, its sanitizer and libFuzzer runtimes (libclang-rt-14-dev)
# and llvm (llvm-symbolizer, for readable sanitizer reports) serve `make test-sanitize` and `make fuzz-smoke`.
# parallel, slurm-wlm and munge serve the cluster-script tests (scripts/parallel_test.sh, scripts/slurm_test.sh; the
# Slurm test starts its own daemons with a private configuration: Debian's slurm units do not start without
# /etc/slurm/slurm.conf).
# The trainer's packages (tools/train, `twinlabel train`; for /usr/bin/python3 only) are part of the set: they take
# about half a minute to install, and `make test` trains tiny models end to end. `--train` installs only those
# (`make train-deps`).
set -euo pipefail
TRAIN_PACKAGES=(python3-numpy python3-torch python3-onnx python3-pil)
PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libopencv-contrib-dev libsqlite3-dev nlohmann-json3-dev libcli11-dev libspdlog-dev
  libassimp-dev libtinygltf-dev libnanoflann-dev
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev ffmpeg
  libglfw3-dev libimgui-dev libgl-dev libegl-dev libegl-mesa0 libgl1-mesa-dri
  libgtest-dev libgmock-dev
  xvfb xauth xdotool x11-apps imagemagick sqlite3 python3-numpy parallel
  clang libclang-rt-14-dev llvm
  slurm-wlm munge
  "${TRAIN_PACKAGES[@]}"
)
if [ "${1:-}" = "--train" ]; then
  PACKAGES=("${TRAIN_PACKAGES[@]}")
elif [ $# -gt 0 ]; then
  echo "usage: scripts/install-deps.sh [--train]" >&2
  exit 2
fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -o DPkg::Lock::Timeout=900 -qq
$SUDO apt-get install -y -qq -o DPkg::Lock::Timeout=900 --no-install-recommends "${missing[@]}"
