# The workstation's headless session model (session/workspace.h): below ui/, so that the CLI and the tests use it
# without a window. Never ImGui, GL or GLFW here.
twinlabel_library(twinlabel_session PUBLIC twinlabel_labelling)
