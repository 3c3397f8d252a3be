#pragma once
// Left/right frames from the stereo layouts laparoscopes record: two files, side-by-side, top-bottom, or
// row-interlaced (even rows left, odd rows right; each field returned at field resolution, height / 2).
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "assets/video_source.h"

namespace twinlabel {

enum class StereoLayout { kTwoFiles, kSideBySide, kTopBottom, kRowInterlaced };

// "two-files", "side-by-side", "top-bottom", "interlaced" (as used on the command line and in projects).
StatusOr<StereoLayout> ParseStereoLayout(const std::string& name);
std::string StereoLayoutName(StereoLayout layout);

struct StereoFramesOptions {
  StereoLayout layout = StereoLayout::kTwoFiles;
  // Interlaced only: true when the left view is on the odd rows instead.
  bool left_on_odd_rows = false;
  VideoOpenOptions video;
  bool Check() const { return video.Check(); }
};

// One stereo pair, both 8-bit BGR of the same size.
struct StereoPair {
  cv::Mat left;
  cv::Mat right;
};

// Stereo frame access over one or two VideoSources; frame numbers as in VideoSource.
class StereoFrames {
 public:
  // `right_path` is used (and required) only for kTwoFiles.
  static StatusOr<std::unique_ptr<StereoFrames>> Open(const std::string& left_path, const std::string& right_path,
                                                      const StereoFramesOptions& options);
  // Size of one view (after splitting), frame count (the shorter file for two files) and fps.
  int width() const { return width_; }
  int height() const { return height_; }
  int64_t frame_count() const { return frame_count_; }
  const VideoInfo& left_info() const { return left_->info(); }
  StatusOr<StereoPair> Frame(int64_t index);

 private:
  StereoFrames() = default;
  StereoFramesOptions options_;
  std::unique_ptr<VideoSource> left_;
  std::unique_ptr<VideoSource> right_;
  int width_ = 0;
  int height_ = 0;
  int64_t frame_count_ = 0;
};

// Splits one packed frame by `layout` (not kTwoFiles); deep copies, each view continuous.
StatusOr<StereoPair> SplitStereoFrame(const cv::Mat& packed, StereoLayout layout, bool left_on_odd_rows = false);

}  // namespace twinlabel
