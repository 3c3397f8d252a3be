twinlabel_library(twinlabel_assets
  PUBLIC twinlabel_core opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
  PRIVATE PkgConfig::FFMPEG assimp::assimp TinyGLTF::TinyGLTF)
