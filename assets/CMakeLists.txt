# TinyGLTF must come before assimp: Debian's libdraco (pulled in by assimp) exports its own, ABI-incompatible copy
# of the tinygltf symbols, and whichever library the executable loads first wins at run time.
twinlabel_library(twinlabel_assets
  PUBLIC twinlabel_core opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
  PRIVATE PkgConfig::FFMPEG TinyGLTF::TinyGLTF assimp::assimp opencv_aruco)
