include(GoogleTest)
twinlabel_test(twinlabel_core_test core twinlabel_core opencv_core opencv_calib3d)
twinlabel_test(twinlabel_assets_test assets twinlabel_assets)
twinlabel_test(twinlabel_tracking_test tracking twinlabel_tracking)
twinlabel_test(twinlabel_labelling_test labelling twinlabel_labelling)
twinlabel_test(twinlabel_session_test session twinlabel_session)
if(TWINLABEL_BUILD_GUI)
  twinlabel_test(twinlabel_ui_test ui twinlabel_ui)
endif()
# End-to-end tests of the executable live in tests/app and run the built binary.
twinlabel_test(twinlabel_app_test app twinlabel_labelling)
if(TARGET twinlabel_app_test)
  add_dependencies(twinlabel_app_test twinlabel)
  target_compile_definitions(twinlabel_app_test PRIVATE TWINLABEL_EXE="$<TARGET_FILE:twinlabel>")
endif()
# The GNU parallel runners of docs/cluster.md (scripts/parallel_track.sh, parallel_batch.sh) on this machine.
if(TARGET twinlabel)
  add_test(NAME twinlabel_parallel_scripts
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/parallel_test.sh $<TARGET_FILE:twinlabel>
                   ${PROJECT_BINARY_DIR}/parallel_test)
  set_tests_properties(twinlabel_parallel_scripts PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  # The Slurm job-array scripts on a private single-node Slurm that the test starts and stops (skips without root,
  # slurm-wlm or munge).
  add_test(NAME twinlabel_slurm_scripts
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/slurm_test.sh $<TARGET_FILE:twinlabel> ${PROJECT_BINARY_DIR}/slurm_test)
  set_tests_properties(twinlabel_slurm_scripts PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
# The workstation driven end to end with xdotool under Xvfb (scripts/gui_smoke.sh; exit 77 = tool missing).
# It sends its X events without waiting for frames: the workstation queues input and hands it to ImGui a frame at a
# time (ui/input_trickle.h), so the result does not depend on how fast the software renderer draws.
option(TWINLABEL_GUI_SMOKE "Register the xdotool GUI smoke test with ctest" ON)
if(TWINLABEL_BUILD_GUI AND TWINLABEL_GUI_SMOKE AND TARGET twinlabel)
  add_test(NAME twinlabel_gui_smoke
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/gui_smoke.sh $<TARGET_FILE:twinlabel> ${PROJECT_BINARY_DIR}/gui_smoke)
  set_tests_properties(twinlabel_gui_smoke PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "TWINLABEL_SMOKE_OWN_XVFB=1")
  # The same workstation driven by a script of input events (twinlabel gui --script): a labelling pass (preset
  # view, keyframes, track, export) checked in the project afterwards (scripts/gui_script_test.sh).
  add_test(NAME twinlabel_gui_script
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/gui_script_test.sh $<TARGET_FILE:twinlabel>
                   ${PROJECT_BINARY_DIR}/gui_script)
  set_tests_properties(twinlabel_gui_script PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  # Observed contours in the workstation: draw, edit vertices, delete, undo each, the contour error at the GT pose,
  # register to contours and accept; every result read back through the CLI (scripts/gui_contours_test.sh).
  add_test(NAME twinlabel_gui_contours
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/gui_contours_test.sh $<TARGET_FILE:twinlabel>
                   ${PROJECT_BINARY_DIR}/gui_contours)
  set_tests_properties(twinlabel_gui_contours PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  # Keyframe proposals confirmed in the workstation: P, Enter, Enter, X, Enter, Ctrl+Z over five pending proposals,
  # the states, keyframes (provenance) and audit rows read back (scripts/gui_proposals_test.sh).
  add_test(NAME twinlabel_gui_proposals
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/gui_proposals_test.sh $<TARGET_FILE:twinlabel>
                   ${PROJECT_BINARY_DIR}/gui_proposals)
  set_tests_properties(twinlabel_gui_proposals PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
