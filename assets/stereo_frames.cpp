#include "assets/stereo_frames.h"

namespace twinlabel {

StatusOr<StereoLayout> ParseStereoLayout(const std::string& name) {
  if (name == "two-files") return StereoLayout::kTwoFiles;
  if (name == "side-by-side" || name == "sbs") return StereoLayout::kSideBySide;
  if (name == "top-bottom" || name == "tb") return StereoLayout::kTopBottom;
  if (name == "interlaced" || name == "row-interlaced") return StereoLayout::kRowInterlaced;
  return Status::Error("unknown stereo layout '" + name + "' (two-files, side-by-side, top-bottom, interlaced)");
}

std::string StereoLayoutName(StereoLayout layout) {
  switch (layout) {
    case StereoLayout::kTwoFiles: return "two-files";
    case StereoLayout::kSideBySide: return "side-by-side";
    case StereoLayout::kTopBottom: return "top-bottom";
    case StereoLayout::kRowInterlaced: return "interlaced";
  }
  return "two-files";
}

StatusOr<StereoPair> SplitStereoFrame(const cv::Mat& packed, StereoLayout layout, bool left_on_odd_rows) {
  if (packed.empty()) return Status::Error("empty stereo frame");
  StereoPair pair;
  switch (layout) {
    case StereoLayout::kTwoFiles:
      return Status::Error("a two-file stereo source has no packed frame to split");
    case StereoLayout::kSideBySide: {
      if (packed.cols % 2 != 0) return Status::Error("side-by-side frame width must be even");
      const int half = packed.cols / 2;
      pair.left = packed(cv::Rect(0, 0, half, packed.rows)).clone();
      pair.right = packed(cv::Rect(half, 0, half, packed.rows)).clone();
      return pair;
    }
    case StereoLayout::kTopBottom: {
      if (packed.rows % 2 != 0) return Status::Error("top-bottom frame height must be even");
      const int half = packed.rows / 2;
      pair.left = packed(cv::Rect(0, 0, packed.cols, half)).clone();
      pair.right = packed(cv::Rect(0, half, packed.cols, half)).clone();
      return pair;
    }
    case StereoLayout::kRowInterlaced: {
      if (packed.rows % 2 != 0) return Status::Error("interlaced frame height must be even");
      const int half = packed.rows / 2;
      cv::Mat even(half, packed.cols, packed.type());
      cv::Mat odd(half, packed.cols, packed.type());
      for (int r = 0; r < half; ++r) {
        packed.row(2 * r).copyTo(even.row(r));
        packed.row(2 * r + 1).copyTo(odd.row(r));
      }
      pair.left = left_on_odd_rows ? odd : even;
      pair.right = left_on_odd_rows ? even : odd;
      return pair;
    }
  }
  return Status::Error("unknown stereo layout");
}

StatusOr<std::unique_ptr<StereoFrames>> StereoFrames::Open(const std::string& left_path,
                                                           const std::string& right_path,
                                                           const StereoFramesOptions& options) {
  if (!options.Check()) return Status::Error("invalid stereo options");
  std::unique_ptr<StereoFrames> stereo(new StereoFrames());
  stereo->options_ = options;
  auto left = VideoSource::Open(left_path, options.video);
  if (!left.ok()) return left.status();
  stereo->left_ = std::move(left).value();
  const VideoInfo& info = stereo->left_->info();
  stereo->frame_count_ = info.frame_count;
  switch (options.layout) {
    case StereoLayout::kTwoFiles: {
      if (right_path.empty()) return Status::Error("two-file stereo needs the right video");
      auto right = VideoSource::Open(right_path, options.video);
      if (!right.ok()) return right.status();
      stereo->right_ = std::move(right).value();
      const VideoInfo& r = stereo->right_->info();
      if (r.width != info.width || r.height != info.height) {
        return Status::Error("left and right videos differ in size: " + std::to_string(info.width) + "x" +
                             std::to_string(info.height) + " vs " + std::to_string(r.width) + "x" +
                             std::to_string(r.height));
      }
      stereo->frame_count_ = std::min(info.frame_count, r.frame_count);
      stereo->width_ = info.width;
      stereo->height_ = info.height;
      break;
    }
    case StereoLayout::kSideBySide:
      if (info.width % 2 != 0) return Status::Error("side-by-side video width must be even");
      stereo->width_ = info.width / 2;
      stereo->height_ = info.height;
      break;
    case StereoLayout::kTopBottom:
    case StereoLayout::kRowInterlaced:
      if (info.height % 2 != 0) return Status::Error("stereo video height must be even for this layout");
      stereo->width_ = info.width;
      stereo->height_ = info.height / 2;
      break;
  }
  return stereo;
}

StatusOr<StereoPair> StereoFrames::Frame(int64_t index) {
  if (index < 0 || index >= frame_count_) {
    return Status::Error("stereo frame " + std::to_string(index) + " is out of range (0-" +
                         std::to_string(frame_count_ - 1) + ")");
  }
  auto left = left_->Frame(index);
  if (!left.ok()) return left.status();
  if (options_.layout != StereoLayout::kTwoFiles) {
    return SplitStereoFrame(*left, options_.layout, options_.left_on_odd_rows);
  }
  auto right = right_->Frame(index);
  if (!right.ok()) return right.status();
  return StereoPair{std::move(left).value(), std::move(right).value()};
}

}  // namespace twinlabel
