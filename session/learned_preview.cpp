#include "session/learned_preview.h"

#include <chrono>
#include <cstdio>

#include "labelling/project_store.h"

namespace twinlabel {
namespace {

constexpr const char* kOwner = "learned";

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The worker for the current model, video and sequence; remade when one of them changed.
void EnsureWorker(Workspace& app, LearnedState& st) {
  Session& s = *app.session;
  const VideoSource* video = s.video().get();
  if (st.worker && st.worker_video == video && st.worker_network == st.network.get() &&
      st.worker_sequence_id == s.sequence().id)
    return;
  st.worker.reset();
  st.requested_frame = -1;
  st.worker_video = video;
  st.worker_network = st.network.get();
  st.worker_sequence_id = s.sequence().id;
  if (!video || !st.network || !s.has_camera()) return;
  auto standardiser = st.network->MakeStandardiser(s.camera());
  if (!standardiser.ok()) {
    st.model_message = "live preview off: " + standardiser.status().message();
    st.live = false;
    return;
  }
  auto shared_standardiser = std::make_shared<FrameStandardiser>(std::move(standardiser).value());
  std::shared_ptr<VideoSource> source = s.video();
  std::shared_ptr<PoseNetwork> network = st.network;
  const std::optional<Rigid3> prototype_from_twin =
      s.twin() ? s.twin()->prototype_from_twin : std::optional<Rigid3>();
  st.worker = std::make_unique<LatestWinsWorker<LearnedPreviewResult>>(
      [source, network, shared_standardiser, prototype_from_twin](int64_t frame) {
        LearnedPreviewResult r;
        try {
          auto t0 = std::chrono::steady_clock::now();
          auto image = source->Frame(frame);
          r.decode_ms = MsSince(t0);
          if (!image.ok()) {
            r.error = image.status().message();
            r.finished_at = std::chrono::steady_clock::now();
            return r;
          }
          t0 = std::chrono::steady_clock::now();
          auto p = network->PredictFrame(*shared_standardiser, *image, prototype_from_twin);
          r.ms = MsSince(t0);
          if (!p.ok()) {
            r.error = p.status().message();
            r.finished_at = std::chrono::steady_clock::now();
            return r;
          }
          r.cam_from_twin = p->cam_from_twin;
          r.orthonormality_error = p->orthonormality_error;
          r.range = CheckTrainingRange(network->card(), *p);
        } catch (const std::exception& e) {
          r.error = e.what();
        }
        r.finished_at = std::chrono::steady_clock::now();
        return r;
      });
}

// The line of figures under a live prediction: timings, the error against the frame's label when it has one, and
// the first reason the prediction lies outside the model's training data when it does.
std::string Figures(const LearnedState& st, const Session& s, const LearnedPreviewResult& r, int64_t frame) {
  char buf[256];
  int n = std::snprintf(buf, sizeof(buf), "net %.1f ms, decode %.1f ms, request to result %.1f ms", r.ms, r.decode_ms,
                        st.last_latency_ms);
  const std::map<int64_t, PoseLabel> labels = [&] {
    std::map<int64_t, PoseLabel> one;
    if (auto k = s.keyframes().find(frame); k != s.keyframes().end())
      one[frame] = {k->second.cam_from_twin, "keyframe"};
    else if (auto p = s.frame_poses().find(frame);
             p != s.frame_poses().end() && p->second.source != PoseSource::kRegisteredLearned)
      one[frame] = {p->second.cam_from_twin, PoseSourceName(p->second.source)};
    return one;
  }();
  if (auto it = labels.find(frame); it != labels.end() && s.twin() && n > 0 && n < static_cast<int>(sizeof(buf))) {
    const PoseError e = ComparePoses(*s.twin(), r.cam_from_twin, it->second.cam_from_twin);
    std::snprintf(buf + n, sizeof(buf) - n, "\nvs the %s label: %.1f mm, %.1f deg, vertex %.1f mm", it->second.source.c_str(),
                  e.translation_mm, e.rotation_deg, e.vertex_mm);
  }
  std::string out = buf;
  if (r.range.outside && !r.range.reasons.empty())
    out += "\noutside the model's training data: " + r.range.reasons.front();
  return out;
}

}  // namespace

LearnedState& Learned(Workspace& app) {
  if (!app.learned) app.learned = std::make_shared<LearnedState>();
  return *app.learned;
}

Status LoadLearnedModel(Workspace& app, const std::string& model_path, const std::string& card_path) {
  LearnedState& st = Learned(app);
  auto network = PoseNetwork::Load(model_path, card_path);
  if (!network.ok()) {
    st.model_message = network.status().message();
    return network.status();
  }
  st.worker.reset();  // it holds the old network
  st.network = std::make_shared<PoseNetwork>(std::move(network).value());
  st.model_path = model_path;
  st.card_path = card_path.empty() ? DefaultCardPath(model_path) : card_path;
  const PoseNetworkCard& c = st.network->card();
  st.model_message = "version " + c.version + ", input " + std::to_string(c.input_size) + "x" +
                     std::to_string(c.input_size) + (c.frame == PoseNetworkFrame::kPrototype ? ", prototype frame" : ", twin frame");
  st.last.reset();
  st.requested_frame = -1;
  if (app.preview.active && app.preview.owner == kOwner) ClearPosePreview(app.preview);
  return Status::Ok();
}

std::map<int64_t, PoseLabel> SessionLabels(const Session& session) {
  std::map<int64_t, PoseLabel> labels;
  for (const auto& [f, p] : session.frame_poses())
    if (p.source != PoseSource::kRegisteredLearned) labels[f] = {p.cam_from_twin, PoseSourceName(p.source)};
  for (const auto& [f, k] : session.keyframes()) labels[f] = {k.cam_from_twin, PoseSourceName(k.source)};
  return labels;
}

void PumpLearnedPreview(Workspace& app) {
  if (!app.learned) return;
  LearnedState& st = *app.learned;
  if (!st.live || !app.session || !st.network) {
    if (st.worker && !st.live) st.worker.reset();
    if (app.preview.active && app.preview.owner == kOwner && !st.live) ClearPosePreview(app.preview);
    return;
  }
  Session& s = *app.session;
  EnsureWorker(app, st);
  if (!st.worker) return;
  if (st.requested_frame != s.frame()) {
    st.requested_frame = s.frame();
    st.requested_at = std::chrono::steady_clock::now();  // before: the worker may finish before Request returns
    st.requested_id = st.worker->Request(s.frame());
  }
  auto done = st.worker->Poll();
  if (!done) return;
  // Only the frame asked for last is shown; an older result means a newer request is already on its way.
  if (done->request_id != st.requested_id || done->key != s.frame()) return;
  st.last_latency_ms =
      std::chrono::duration<double, std::milli>(done->result.finished_at - st.requested_at).count();
  st.last = done->result;
  st.last_frame = done->key;
  if (!done->result.error.empty()) {
    app.Report(Status::Error("learned preview, frame " + std::to_string(done->key) + ": " + done->result.error));
    return;
  }
  // Another registration's preview of this very frame stays (the user asked for it explicitly).
  if (PosePreviewApplies(app.preview, s) && app.preview.owner != kOwner) return;
  ShowPosePreview(app.preview, s, done->result.cam_from_twin, kOwner, PoseSource::kRegisteredLearned,
                  Figures(st, s, done->result, done->key));
  ++st.previews_shown;
}

void SetLearnedErrorSeries(Workspace& app, const LearnedBatchResult& batch, int64_t sequence_id) {
  std::erase_if(app.extra_plots, [](const ExtraPlotSeries& p) { return p.owner == kOwner; });
  ExtraPlotSeries t{"learned - label: translation (mm)", kOwner, 0xffb45ae6u, sequence_id, {}};
  ExtraPlotSeries r{"learned - label: rotation (deg)", kOwner, 0xff8c50c8u, sequence_id, {}};
  for (const LearnedFrameResult& f : batch.frames) {
    if (!f.error) continue;
    t.points.push_back({f.frame, f.error->translation_mm});
    r.points.push_back({f.frame, f.error->rotation_deg});
  }
  if (t.points.empty()) return;
  app.extra_plots.push_back(std::move(t));
  app.extra_plots.push_back(std::move(r));
}

void StartLearnedBatchJob(Workspace& app, const LearnedBatchOptions& options) {
  LearnedState& st = Learned(app);
  if (!app.session || !app.session->twin() || app.session->video_path().empty()) {
    app.Flash("open a sequence with a video and a twin first");
    return;
  }
  if (!st.network) {
    app.Flash("load a model first");
    return;
  }
  if (app.tasks.Running(kLearnedBatchJob)) {
    app.Flash("a learned batch is already running (Jobs tab)");
    return;
  }
  Session& s = *app.session;
  if (s.editing()) app.Report(s.EndPoseEdit("align twin"));
  const int64_t stride = std::max<int64_t>(options.stride, 1);
  std::vector<int64_t> frames;
  for (int64_t f = 0; f < s.frame_count(); f += stride) frames.push_back(f);
  // The worker gets copies and its own network, video and project connection; it never touches the session.
  const std::string model = st.model_path, card = st.card_path, video_path = s.video_path();
  const std::string project = s.store().path();
  const int64_t sequence_id = s.sequence().id;
  const CameraModel camera = s.camera();
  auto twin = std::make_shared<const PatientTwin>(*s.twin());
  auto labels = std::make_shared<const std::map<int64_t, PoseLabel>>(SessionLabels(s));
  auto result = std::make_shared<LearnedBatchResult>();
  const bool write = options.write;
  auto work = [=](Job& j) -> Status {
    auto network = PoseNetwork::Load(model, card);
    if (!network.ok()) return network.status();
    VideoOpenOptions vo;
    vo.cache_bytes = size_t(32) << 20;
    auto video = VideoSource::Open(video_path, vo);
    if (!video.ok()) return video.status();
    auto r = RunPoseNetworkBatch(*network, **video, camera, *twin, frames, *labels, &j);
    if (!r.ok()) return r.status();
    *result = std::move(r).value();
    if (result->cancelled) return Status::Ok();  // nothing stored; Job::Run marks it cancelled
    if (write) {
      auto store = ProjectStore::Open(project);
      if (!store.ok()) return store.status();
      std::vector<FramePose> poses;
      for (const LearnedFrameResult& f : result->frames) {
        FramePose fp;
        fp.frame = f.frame;
        fp.cam_from_twin = f.cam_from_twin;
        fp.source = PoseSource::kRegisteredLearned;
        poses.push_back(fp);
      }
      if (Status w = (*store)->WriteFramePoses(sequence_id, poses, "register_learned"); !w.ok()) return w;
    }
    int64_t labelled = 0;
    const PoseError e = result->MeanError(&labelled);
    char buf[200];
    std::snprintf(buf, sizeof(buf), "%zu frames, %.1f fps, net %.1f ms/frame; %lld labelled: %.1f mm, %.1f deg, "
                  "vertex %.1f mm%s", result->frames.size(), result->FramesPerSecond(), result->MeanMs(),
                  static_cast<long long>(labelled), e.translation_mm, e.rotation_deg, e.vertex_mm,
                  write ? "; stored" : "");
    j.SetStatusText(buf);
    return Status::Ok();
  };
  auto on_done = [&app, result, sequence_id, write] {
    Workspace& a = app;
    LearnedState& ls = Learned(a);
    ls.batch = result;
    ls.batch_sequence_id = sequence_id;
    ls.batch_written = write;
    SetLearnedErrorSeries(a, *result, sequence_id);
    if (write && a.session) {
      a.Report(a.session->Reload());
      a.overlay_dirty = true;
    }
    a.Flash("learned batch finished" + std::string(write ? ": registered_learned poses stored" : ""));
  };
  app.tasks.Launch(kLearnedBatchJob, std::move(work), std::move(on_done));
  app.Flash("learned batch started (Jobs tab)");
}

}  // namespace twinlabel
