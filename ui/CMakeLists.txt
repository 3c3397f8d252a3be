twinlabel_library(twinlabel_ui
  PUBLIC twinlabel_labelling PkgConfig::IMGUI glfw OpenGL::OpenGL OpenGL::EGL ${CMAKE_DL_LIBS})
