include(GoogleTest)
twinlabel_test(twinlabel_core_test core twinlabel_core opencv_core opencv_calib3d)
twinlabel_test(twinlabel_assets_test assets twinlabel_assets)
twinlabel_test(twinlabel_tracking_test tracking twinlabel_tracking)
twinlabel_test(twinlabel_labelling_test labelling twinlabel_labelling)
if(TWINLABEL_BUILD_GUI)
  twinlabel_test(twinlabel_ui_test ui twinlabel_ui)
endif()
# End-to-end tests of the executable live in tests/app and run the built binary.
twinlabel_test(twinlabel_app_test app twinlabel_labelling)
if(TARGET twinlabel_app_test)
  add_dependencies(twinlabel_app_test twinlabel)
  target_compile_definitions(twinlabel_app_test PRIVATE TWINLABEL_EXE="$<TARGET_FILE:twinlabel>")
endif()
# The workstation driven end to end with xdotool under Xvfb (scripts/gui_smoke.sh; exit 77 = tool missing).
# Not registered by default: the keys do reach the window under Xvfb, but ImGui 1.86 samples the key state once per
# frame, so on a loaded machine (software GL, a few frames per second) a short press can be missed and a held
# one can auto-repeat (seen: frame 14 instead of 13, a missed Ctrl+Shift+Z while a build ran beside it). It passes
# the keyframe/drag/quit steps on a quiet machine. Turn it on with -DTWINLABEL_GUI_SMOKE=ON.
option(TWINLABEL_GUI_SMOKE "Register the xdotool GUI smoke test with ctest" OFF)
if(TWINLABEL_BUILD_GUI AND TWINLABEL_GUI_SMOKE AND TARGET twinlabel)
  add_test(NAME twinlabel_gui_smoke
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/gui_smoke.sh $<TARGET_FILE:twinlabel> ${PROJECT_BINARY_DIR}/gui_smoke)
  set_tests_properties(twinlabel_gui_smoke PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "TWINLABEL_SMOKE_OWN_XVFB=1")
endif()
