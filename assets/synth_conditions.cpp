#include "assets/synth_conditions.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

namespace twinlabel {
namespace {

constexpr const char* kFormat = "twinlabel-synth-conditions";

// Rounded for a readable file; 1e-6 is far below any threshold that matters.
double Round6(double v) { return std::round(v * 1e6) / 1e6; }

}  // namespace

bool SynthFrameConditions::Has(const std::string& condition) const {
  return std::find(conditions.begin(), conditions.end(), condition) != conditions.end();
}

Status WriteSynthConditions(const std::string& path, const SynthConditions& c) {
  nlohmann::json doc;
  doc["format"] = kFormat;
  doc["version"] = 1;
  doc["fps"] = c.fps;
  doc["width"] = c.width;
  doc["height"] = c.height;
  doc["min_visible_fraction"] = c.min_visible_fraction;
  doc["dense_smoke"] = c.dense_smoke;
  doc["degradations"] = c.degradations;
  nlohmann::json overlay = nlohmann::json::array();
  for (const auto& b : c.overlay)
    overlay.push_back({{"name", b.name}, {"box", {b.rect.x, b.rect.y, b.rect.width, b.rect.height}}, {"static", b.is_static}});
  doc["overlay"] = overlay;
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : c.frames)
    frames.push_back({{"index", f.index},
                      {"visible", f.visible},
                      {"twin_fraction", Round6(f.twin_fraction)},
                      {"conditions", f.conditions},
                      {"duplicate_of", f.duplicate_of},
                      {"shown_frame", f.shown_frame},
                      {"smoke_density", Round6(f.smoke_density)},
                      {"blur_px", Round6(f.blur_px)},
                      {"blur_angle_rad", Round6(f.blur_angle_rad)},
                      {"gain", Round6(f.gain)},
                      {"pan_rad", Round6(f.pan_rad)}});
  doc["frames"] = frames;
  std::ofstream out(path);
  out << doc.dump(1) << "\n";
  if (!out) return Status::Error("cannot write " + path);
  return Status::Ok();
}

StatusOr<SynthConditions> ReadSynthConditions(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    return Status::Error(path + ": not JSON (" + e.what() + ")");
  }
  try {
    if (!doc.is_object() || doc.value("format", std::string()) != kFormat)
      return Status::Error(path + ": not a synth conditions file (format '" + std::string(kFormat) + "' expected)");
    if (doc.value("version", 0) != 1) return Status::Error(path + ": unsupported conditions version");
    SynthConditions c;
    c.fps = doc.value("fps", 0.0);
    c.width = doc.value("width", 0);
    c.height = doc.value("height", 0);
    c.min_visible_fraction = doc.value("min_visible_fraction", 0.01);
    c.dense_smoke = doc.value("dense_smoke", 0.85);
    c.degradations = doc.value("degradations", std::vector<std::string>());
    for (const auto& b : doc.value("overlay", nlohmann::json::array())) {
      const auto box = b.at("box").get<std::vector<int>>();
      if (box.size() != 4) return Status::Error(path + ": an overlay box needs [x, y, w, h]");
      c.overlay.push_back({b.value("name", std::string()), cv::Rect(box[0], box[1], box[2], box[3]), b.value("static", true)});
    }
    if (!doc.contains("frames") || !doc["frames"].is_array()) return Status::Error(path + ": no frames array");
    for (const auto& j : doc["frames"]) {
      SynthFrameConditions f;
      f.index = j.at("index").get<int64_t>();
      f.visible = j.at("visible").get<bool>();
      f.twin_fraction = j.value("twin_fraction", 0.0);
      f.conditions = j.value("conditions", std::vector<std::string>());
      f.duplicate_of = j.value("duplicate_of", int64_t{-1});
      f.shown_frame = j.value("shown_frame", f.index);
      f.smoke_density = j.value("smoke_density", 0.0);
      f.blur_px = j.value("blur_px", 0.0);
      f.blur_angle_rad = j.value("blur_angle_rad", 0.0);
      f.gain = j.value("gain", 1.0);
      f.pan_rad = j.value("pan_rad", 0.0);
      if (f.index != static_cast<int64_t>(c.frames.size()))
        return Status::Error(path + ": frame indices must run 0, 1, 2, ... (found " + std::to_string(f.index) + ")");
      c.frames.push_back(std::move(f));
    }
    return c;
  } catch (const nlohmann::json::exception& e) {
    return Status::Error(path + ": bad conditions file (" + e.what() + ")");
  }
}

}  // namespace twinlabel
