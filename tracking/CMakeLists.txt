# nanoflann (header-only) is found in cmake/Dependencies.cmake and lives in the default include path.
twinlabel_library(twinlabel_tracking
  PUBLIC twinlabel_assets opencv_core opencv_imgproc opencv_calib3d opencv_features2d opencv_video opencv_dnn)
