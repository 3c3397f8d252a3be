twinlabel_library(twinlabel_ui
  PUBLIC twinlabel_session PkgConfig::IMGUI glfw OpenGL::OpenGL OpenGL::EGL ${CMAKE_DL_LIBS})
