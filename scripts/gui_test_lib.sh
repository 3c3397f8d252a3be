# Shared start of the scripted workstation tests (gui_script_test.sh, gui_contours_test.sh, gui_proposals_test.sh),
# sourced by each: `source "$(dirname "$0")/gui_test_lib.sh"; gui_test_init NAME "$@"`.
#
# gui_test_init NAME TWINLABEL_EXE [WORK_DIR] sets EXE (absolute) and WORK (default: a fresh
# /tmp/twinlabel_NAME.XXXXXX); with no display it runs the calling script again under xvfb-run with the same EXE and
# WORK; it checks the tools the tests read results with (sqlite3, python3); then it makes WORK, changes into it and
# points XDG_CONFIG_HOME there so that no user settings are read. A missing tool exits 77 (ctest SKIP).
# fail MESSAGE prints "FAIL: MESSAGE" and exits 1.

gui_test_init() {
  local name=$1
  shift
  EXE=$(realpath "$1")
  WORK=${2:-$(mktemp -d "/tmp/twinlabel_$name.XXXXXX")}
  if [[ -z "${DISPLAY:-}" && "${TWINLABEL_SCRIPT_INNER:-}" != 1 ]]; then
    command -v xvfb-run >/dev/null || { echo "SKIP: xvfb-run not installed"; exit 77; }
    TWINLABEL_SCRIPT_INNER=1 exec xvfb-run -a -s "-screen 0 1280x1024x24" "$0" "$EXE" "$WORK"
  fi
  local tool
  for tool in sqlite3 python3; do
    command -v "$tool" >/dev/null || { echo "SKIP: $tool not installed"; exit 77; }
  done
  mkdir -p "$WORK"
  cd "$WORK"
  export XDG_CONFIG_HOME="$WORK/config"
}

fail() { echo "FAIL: $*"; exit 1; }
