# The workstation's headless session model (session/workspace.h): below ui/, so that the CLI and the tests use it
# without a window. Never ImGui, GL or GLFW here.
twinlabel_library(twinlabel_session PUBLIC twinlabel_labelling)
# The trainer `twinlabel train` and the GUI's Train form run unless --trainer or $TWINLABEL_TRAINER names another.
target_compile_definitions(twinlabel_session PRIVATE
  TWINLABEL_TRAINER_DEFAULT="${PROJECT_SOURCE_DIR}/tools/train/train_pose_net.py")
