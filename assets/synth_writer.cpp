#include "assets/synth_writer.h"

#include <chrono>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "assets/calibration_io.h"
#include "assets/pose_track.h"
#include "assets/synth_effects.h"
#include "assets/twin_io.h"
#include "assets/video_writer.h"

namespace twinlabel {
namespace {

struct RenderedPair {
  SynthFrame left;
  std::optional<SynthFrame> right;
};

// The truth of frame `index` as rendered (before the recorder's duplicates).
SynthFrameConditions FrameConditions(const SynthScene& scene, int index, double twin_fraction) {
  const SynthFrameDegrade& d = scene.schedule.frames[index];
  const SynthDegradeOptions& o = scene.schedule.options;
  SynthFrameConditions c;
  c.index = index;
  c.shown_frame = index;
  c.twin_fraction = twin_fraction;
  c.pan_rad = d.pan_rad;
  const bool interrupted = d.black || d.blank;
  if (d.black) c.conditions.push_back(DegradationName(SynthDegradation::kBlack));
  if (d.blank) c.conditions.push_back(DegradationName(SynthDegradation::kBlank));
  if (!interrupted) {
    c.smoke_density = d.smoke_density;
    c.blur_px = d.blur_px >= 1.0 ? d.blur_px : 0.0;
    c.blur_angle_rad = c.blur_px > 0 ? d.blur_angle_rad : 0.0;
    c.gain = d.gain;
    if (d.smoke_density > 0) c.conditions.push_back(DegradationName(SynthDegradation::kSmoke));
    if (o.Has(SynthDegradation::kSpeculars) && o.specular_blobs > 0 && twin_fraction > 0)
      c.conditions.push_back(DegradationName(SynthDegradation::kSpeculars));
    if (c.blur_px > 0) c.conditions.push_back(DegradationName(SynthDegradation::kBlur));
    if (d.exposure_step) c.conditions.push_back(DegradationName(SynthDegradation::kExposure));
    if (o.Has(SynthDegradation::kFlicker)) c.conditions.push_back(DegradationName(SynthDegradation::kFlicker));
  }
  if (o.Has(SynthDegradation::kOverlay)) c.conditions.push_back(DegradationName(SynthDegradation::kOverlay));
  if (d.pan_rad != 0) c.conditions.push_back(DegradationName(SynthDegradation::kLeaveView));
  const bool out_of_view = twin_fraction < o.min_visible_fraction;
  if (out_of_view) c.conditions.push_back("out-of-view");
  c.visible = !interrupted && !out_of_view && d.smoke_density < o.dense_smoke;
  return c;
}

cv::Mat TwinMask(const cv::Mat& labels, int num_twin, size_t* twin_pixels) {
  cv::Mat mask(labels.size(), CV_8UC1);
  size_t count = 0;
  for (int y = 0; y < labels.rows; ++y) {
    const int16_t* row = labels.ptr<int16_t>(y);
    uint8_t* out = mask.ptr<uint8_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      const bool twin = row[x] >= 0 && row[x] < num_twin;
      out[x] = twin ? 255 : 0;
      count += twin;
    }
  }
  if (twin_pixels != nullptr) *twin_pixels = count;
  return mask;
}

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json SceneMetadata(const SynthScene& scene) {
  const SynthSceneOptions& o = scene.options;
  const SynthKidneyAnatomy& a = scene.kidney.anatomy;
  nlohmann::json doc;
  doc["generator"] = "twinlabel synth";
  doc["preset"] = PresetName(o.preset);
  doc["seed"] = o.seed;
  doc["frames"] = o.num_frames;
  doc["width"] = o.width;
  doc["height"] = o.height;
  doc["fps"] = o.fps;
  doc["breathing"] = o.breathing;
  doc["distortion"] = o.distortion;
  doc["stereo"] = scene.IsStereo();
  if (scene.IsStereo()) doc["baseline_mm"] = o.baseline_mm;
  doc["units"] = "mm";
  doc["anatomy"] = {{"half_size", Vec(a.half_size)},
                    {"bend_mm", a.bend_mm},
                    {"hilum_depth", a.hilum_depth},
                    {"hilum_point", Vec(a.hilum_point)}};
  if (a.has_tumours) {
    doc["anatomy"]["exophytic_tumour"] = {{"centre", Vec(a.exophytic_centre)}, {"radius", a.exophytic_radius}};
    doc["anatomy"]["endophytic_tumour"] = {{"centre", Vec(a.endophytic_centre)}, {"radius", a.endophytic_radius}};
  }
  nlohmann::json instrument = nlohmann::json::array(), light = nlohmann::json::array();
  for (const auto& f : scene.frames) {
    instrument.push_back(f.instrument_visible);
    light.push_back(std::round(1000.0 * f.light_gain) / 1000.0);
  }
  doc["instrument_in_scene"] = instrument;
  doc["light_gain"] = light;
  if (o.degrade.Any()) {
    nlohmann::json degradations = DegradeOptionsToJson(o.degrade);
    nlohmann::json spans = nlohmann::json::array();
    for (const auto& span : scene.schedule.spans)
      spans.push_back({{"kind", DegradationName(span.kind)}, {"first", span.first}, {"last", span.last}, {"peak", span.peak}});
    degradations["events"] = spans;
    doc["degradations"] = degradations;
  }
  return doc;
}

}  // namespace

Status RenderSynthSequence(const SynthScene& scene, const SynthRenderOptions& render_options, int threads,
                           const SynthFrameConsumer& consume, const SynthFramePostProcess& post) {
  if (threads < 1) return Status::Error("render threads must be at least 1");
  const int n = static_cast<int>(scene.frames.size());
  const int window = 2 * threads;
  std::mutex mutex;
  std::condition_variable changed;
  std::map<int, RenderedPair> ready;
  int next_to_render = 0, next_to_consume = 0;
  bool stop = false;
  std::exception_ptr failure;

  auto worker = [&]() {
    try {
      SynthRenderer renderer(scene, render_options);
      for (;;) {
        int index;
        {
          std::unique_lock<std::mutex> lock(mutex);
          changed.wait(lock, [&] { return stop || next_to_render >= n || next_to_render < next_to_consume + window; });
          if (stop || next_to_render >= n) return;
          index = next_to_render++;
        }
        RenderedPair pair;
        pair.left = renderer.Render(index, SynthView::kLeft);
        if (scene.IsStereo()) pair.right = renderer.Render(index, SynthView::kRight);
        if (post) post(index, pair.left, pair.right ? &*pair.right : nullptr);
        std::lock_guard<std::mutex> lock(mutex);
        ready.emplace(index, std::move(pair));
        changed.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
      changed.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min(threads, std::max(n, 1)); ++t) pool.emplace_back(worker);

  Status status;
  for (int i = 0; i < n && status.ok(); ++i) {
    RenderedPair pair;
    {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return stop || ready.count(i) > 0; });
      if (ready.count(i) == 0) break;  // a worker failed
      pair = std::move(ready.at(i));
      ready.erase(i);
      next_to_consume = i + 1;
      changed.notify_all();
    }
    status = consume(i, pair.left, pair.right ? &*pair.right : nullptr);
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    stop = true;
    changed.notify_all();
  }
  for (auto& t : pool) t.join();
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const std::exception& e) {
      return Status::Error(std::string("rendering failed: ") + e.what());
    }
  }
  return status;
}

StatusOr<SynthWriteResult> WriteSynthScene(const std::string& dir, const SynthScene& scene,
                                           const SynthWriteOptions& options) {
  namespace fs = std::filesystem;
  if (!options.Check()) return Status::Error("invalid synth write options (threads 1-64, gop >= 1, crf 0-51)");
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::Error("cannot create output folder " + dir + ": " + ec.message());
  SynthWriteResult result;
  const fs::path root(dir);
  result.video_path = (root / "video.mp4").string();
  if (scene.IsStereo()) result.right_video_path = (root / "right.mp4").string();
  result.calibration_path = (root / "calib.yaml").string();
  result.ground_truth_path = (root / "gt.json").string();
  result.metadata_path = (root / "synth.json").string();
  result.conditions_path = (root / "conditions.json").string();

  // An output of an earlier (stereo) run that this one would not overwrite.
  fs::remove(root / "right.mp4", ec);

  StatusOr<std::string> twin_json = SaveTwin((root / "twin").string(), scene.kidney.twin);
  if (!twin_json.ok()) return twin_json.status().WithContext("writing the twin");
  result.twin_path = *twin_json;
  if (Status s = SaveCalibration(result.calibration_path, scene.MakeCalibration()); !s.ok())
    return s.WithContext("writing the calibration");
  {
    std::ofstream meta(result.metadata_path);
    meta << SceneMetadata(scene).dump(1) << "\n";
    if (!meta) return Status::Error("cannot write " + result.metadata_path);
  }

  VideoWriterOptions video_options;
  video_options.fps = scene.options.fps;
  video_options.gop = options.gop;
  video_options.crf = options.crf;
  video_options.max_b_frames = 0;
  video_options.threads = 1;  // single-threaded x264: identical bytes on every run
  const int w = scene.camera.width, h = scene.camera.height;
  auto left = VideoWriter::Open(result.video_path, w, h, video_options);
  if (!left.ok()) return left.status().WithContext(result.video_path);
  std::unique_ptr<VideoWriter> right;
  if (scene.IsStereo()) {
    auto r = VideoWriter::Open(result.right_video_path, w, h, video_options);
    if (!r.ok()) return r.status().WithContext(result.right_video_path);
    right = std::move(*r);
  }

  const int n = static_cast<int>(scene.frames.size());
  double fraction_sum = 0, fraction_min = 1;
  const int num_twin = static_cast<int>(scene.kidney.twin.structures.size());
  const bool degraded = scene.options.degrade.Any() && static_cast<int>(scene.schedule.frames.size()) == n;
  SynthConditions& conditions = result.conditions;
  conditions.fps = scene.options.fps;
  conditions.width = w;
  conditions.height = h;
  conditions.min_visible_fraction = scene.options.degrade.min_visible_fraction;
  conditions.dense_smoke = scene.options.degrade.dense_smoke;
  conditions.degradations = DegradationNames(scene.options.degrade.enabled);
  if (scene.options.degrade.Has(SynthDegradation::kOverlay)) conditions.overlay = SynthOverlayLayout(w, h);
  // The image effects run on the render threads (a pure function of the frame and its index); duplicated
  // frames are left alone there, the recorder repeats the previous output instead.
  const SynthFramePostProcess degrade = [&scene, num_twin](int index, SynthFrame& l, SynthFrame* r) {
    if (scene.schedule.frames[index].duplicate) return;
    ApplyDegradations(scene.schedule, index, TwinMask(l.labels, num_twin, nullptr), l.bgr, 0);
    if (r != nullptr) ApplyDegradations(scene.schedule, index, TwinMask(r->labels, num_twin, nullptr), r->bgr, 1);
  };
  cv::Mat last_left, last_right;  // the previous frame as written (the recorder repeats it for duplicates)
  Status status = RenderSynthSequence(scene, options.render, options.threads,
                                      [&](int index, const SynthFrame& l, const SynthFrame* r) -> Status {
    size_t twin_pixels = 0;
    TwinMask(l.labels, num_twin, &twin_pixels);
    const double fraction = static_cast<double>(twin_pixels) / (static_cast<double>(w) * h);
    SynthFrameConditions truth;
    const cv::Mat* out_left = &l.bgr;
    const cv::Mat* out_right = r != nullptr ? &r->bgr : nullptr;
    if (!degraded) {
      truth = FrameConditions(scene, index, fraction);
    } else if (scene.schedule.frames[index].duplicate && index > 0 && !last_left.empty()) {
      truth = conditions.frames.back();
      truth.index = index;
      truth.duplicate_of = index - 1;
      truth.conditions.push_back(DegradationName(SynthDegradation::kDuplicates));
      out_left = &last_left;
      out_right = last_right.empty() ? nullptr : &last_right;
    } else {
      truth = FrameConditions(scene, index, fraction);
    }
    conditions.frames.push_back(truth);
    if (Status s = (*left)->Write(*out_left); !s.ok()) return s.WithContext(result.video_path);
    if (right && out_right != nullptr)
      if (Status s = right->Write(*out_right); !s.ok()) return s.WithContext(result.right_video_path);
    if (degraded) {
      last_left = *out_left;  // shares the pixels; frames are never rendered into again
      last_right = out_right != nullptr ? *out_right : cv::Mat();
    }
    fraction_sum += fraction;
    fraction_min = std::min(fraction_min, fraction);
    result.frames = index + 1;
    if (options.progress) options.progress(index + 1, n);
    return Status::Ok();
  }, degraded ? degrade : SynthFramePostProcess());
  if (!status.ok()) return status;
  if (Status s = (*left)->Close(); !s.ok()) return s.WithContext(result.video_path);
  if (right)
    if (Status s = right->Close(); !s.ok()) return s.WithContext(result.right_video_path);
  // gt.json describes what each decoded frame shows; degraded scenes add the visibility truth to every frame.
  PoseTrack gt = scene.GroundTruth();
  if (degraded)
    for (size_t i = 0; i < gt.frames.size() && i < conditions.frames.size(); ++i) {
      const SynthFrameConditions& c = conditions.frames[i];
      gt.frames[i].extra["visible"] = c.visible;
      gt.frames[i].extra["twin_fraction"] = std::round(c.twin_fraction * 1e6) / 1e6;
      gt.frames[i].extra["conditions"] = c.conditions;
    }
  if (Status s = WritePoseTrack(result.ground_truth_path, gt); !s.ok()) return s.WithContext("writing the ground truth");
  if (Status s = WriteSynthConditions(result.conditions_path, conditions); !s.ok())
    return s.WithContext("writing the conditions");
  result.mean_twin_fraction = n > 0 ? fraction_sum / n : 0;
  result.min_twin_fraction = n > 0 ? fraction_min : 0;
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace twinlabel
