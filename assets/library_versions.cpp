#include "assets/library_versions.h"

#include <Eigen/Core>
#include <assimp/version.h>
#include <opencv2/core/version.hpp>
#include <opencv2/core/utility.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/avutil.h>
}

namespace twinlabel {
namespace {

std::string Dotted(unsigned version) {  // FFmpeg's AV_VERSION_INT packing
  return std::to_string(version >> 16) + "." + std::to_string((version >> 8) & 0xff) + "." +
         std::to_string(version & 0xff);
}

}  // namespace

std::vector<LibraryVersion> AssetLibraryVersions() {
  std::vector<LibraryVersion> out;
  out.push_back({"OpenCV", cv::getVersionString()});
  out.push_back({"FFmpeg", av_version_info()});
  out.push_back({"libavformat", Dotted(avformat_version())});
  out.push_back({"libavcodec", Dotted(avcodec_version())});
  out.push_back({"assimp", std::to_string(aiGetVersionMajor()) + "." + std::to_string(aiGetVersionMinor()) + "." +
                               std::to_string(aiGetVersionPatch())});
  out.push_back({"Eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                              std::to_string(EIGEN_MINOR_VERSION)});
  return out;
}

}  // namespace twinlabel
