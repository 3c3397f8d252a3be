#include <algorithm>

#include "app/describe.h"
#include "assets/video_source.h"

namespace twinlabel::app {

StatusOr<nlohmann::json> DescribeVideo(const std::string& path) {
  auto source = VideoSource::Open(path);
  if (!source.ok()) return source.status();
  const VideoInfo& info = (*source)->info();
  nlohmann::json doc;
  doc["kind"] = info.is_image_sequence ? "image_sequence" : "video";
  doc["path"] = path;
  doc["frames"] = info.frame_count;
  doc["fps"] = info.fps;
  doc["width"] = info.width;
  doc["height"] = info.height;
  doc["codec"] = info.codec;
  doc["container"] = info.container;
  doc["gop"] = info.max_gop;
  doc["keyframes"] = info.num_keyframes;
  doc["vfr"] = info.variable_frame_rate;
  doc["duration_s"] = info.frame_times_s.empty() ? 0.0 : info.frame_times_s.back() + 1.0 / std::max(info.fps, 1e-9);
  if (!info.damage.empty()) doc["damage"] = info.damage;
  return doc;
}

}  // namespace twinlabel::app
