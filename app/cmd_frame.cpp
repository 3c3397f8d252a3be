#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "app/command.h"
#include "assets/video_source.h"

namespace twinlabel::app {

void SetupFrame(CLI::App& command, Runner& run) {
  auto video = std::make_shared<std::string>();
  auto index = std::make_shared<int64_t>(0);
  auto out = std::make_shared<std::string>();
  command.add_option("VIDEO", *video, "video file or image folder")->required();
  command.add_option("--index", *index, "0-based frame number in presentation order")->required();
  command.add_option("--out", *out, "output image (PNG keeps the frame lossless)")->required();
  run = [video, index, out]() {
    auto source = VideoSource::Open(*video);
    if (!source.ok()) return Fail(source.status());
    auto frame = (*source)->Frame(*index);
    if (!frame.ok()) return Fail(frame.status().WithContext(*video));
    bool written = false;
    try {
      written = cv::imwrite(*out, *frame);
    } catch (const cv::Exception& error) {
      return Fail("cannot write " + *out + ": " + error.what());
    }
    if (!written) return Fail("cannot write " + *out + " (unknown image extension or folder not writable)");
    return kExitOk;
  };
}

}  // namespace twinlabel::app
