#pragma once
// The versions of the libraries the project is built with (compile-time macros) and runs with (run-time calls,
// where a library has one), for the workstation's About window and bug reports.
#include <string>
#include <vector>

namespace twinlabel {

struct LibraryVersion {
  std::string name;     // "OpenCV", "FFmpeg (libavformat)", ...
  std::string version;  // as the library spells it
};

// OpenCV, FFmpeg (libavutil's version string, libavformat and libavcodec), assimp and Eigen.
std::vector<LibraryVersion> AssetLibraryVersions();

}  // namespace twinlabel
