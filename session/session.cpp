#include "session/session.h"

#include <algorithm>

#include "labelling/anomaly_check.h"
#include "labelling/contour_commands.h"
#include "labelling/keyframe_suggestions.h"
#include "labelling/keyframe_timing.h"
#include "labelling/relink.h"
#include "labelling/review_commands.h"
#include "session/manipulation.h"

namespace twinlabel {
namespace {

// The workstation's video: a 512 MiB frame cache and background prefetch around the cursor, so that stepping
// forward or back costs a cache hit instead of a decode.
VideoOpenOptions WorkstationVideoOptions() {
  VideoOpenOptions options;
  options.cache_bytes = size_t(512) << 20;
  options.prefetch = true;
  return options;
}

}  // namespace

const char* PoseOriginName(PoseOrigin origin) {
  switch (origin) {
    case PoseOrigin::kNone: return "none";
    case PoseOrigin::kKeyframe: return "keyframe";
    case PoseOrigin::kStored: return "stored";
    case PoseOrigin::kDraft: return "draft (not a keyframe yet)";
  }
  return "?";
}

StatusOr<std::unique_ptr<Session>> Session::Open(const std::string& project_path, const std::string& sequence,
                                                 Job* job) {
  if (job) job->SetStatusText("opening " + project_path);
  auto store = ProjectStore::Open(project_path);
  if (!store.ok()) return store.status();
  std::unique_ptr<Session> session(new Session());
  session->store_ = std::move(store).value();
  session->history_ = std::make_unique<UndoStack>(*session->store_);
  auto sequences = session->store_->ListSequences();
  if (!sequences.ok()) return sequences.status();
  session->sequences_ = *sequences;
  if (!session->sequences_.empty()) {
    auto found = session->store_->FindSequence(sequence.empty() ? std::to_string(session->sequences_[0].id) : sequence);
    if (!found.ok()) return found.status();
    session->sequence_ = *found;
    session->LoadAssets(job);
    if (job && job->IsCancelRequested()) return CancelledStatus();
    if (Status s = session->Reload(); !s.ok()) return s;
    int64_t frame = 0;
    if (auto saved = session->UiState("frame")) {
      try { frame = std::stoll(*saved); } catch (const std::exception&) { frame = 0; }
    }
    session->SetFrame(frame);
  }
  if (job) job->SetProgress(1.0);
  return session;
}

Session::~Session() = default;

int64_t Session::frame_count() const {
  if (video_) return video_->info().frame_count;
  return std::max<int64_t>(sequence_.frame_count, 0);
}

double Session::fps() const {
  if (video_ && video_->info().fps > 0) return video_->info().fps;
  return sequence_.fps > 0 ? sequence_.fps : 30.0;
}

std::string Session::UiKey(const std::string& what) const { return "seq" + std::to_string(sequence_.id) + "." + what; }

Status Session::SaveUiState(const std::string& key, const std::string& value) {
  if (store_->read_only()) return Status::Ok();
  return store_->SetUiState(UiKey(key), value);
}

std::optional<std::string> Session::UiState(const std::string& key) const {
  auto v = store_->GetSetting("ui." + UiKey(key));
  if (!v.ok()) return std::nullopt;
  return *v;
}

void Session::LoadAssets(Job* job) {
  if (job) { job->SetStatusText("loading the sequence's twin and video"); job->SetProgress(0.2); }
  SequenceLoadOptions options;
  options.tolerant = true;
  options.video = WorkstationVideoOptions();
  StatusOr<SequenceLoad> ctx = LoadSequence(*store_, sequence_, options);
  camera_ = CameraModel();
  camera_.width = 0;
  twin_.reset();
  twin_centroid_ = Eigen::Vector3d::Zero();
  video_.reset();
  video_path_.clear();
  if (!ctx.ok()) {  // the store could not be read: nothing of the sequence is loaded
    problems_ = {{LoadProblem::Kind::kTwin, "", ctx.status().message()}};
    return;
  }
  problems_ = std::move(ctx->problems);
  camera_ = ctx->context.camera;
  if (ctx->twin_loaded) {
    twin_ = std::make_unique<PatientTwin>(std::move(ctx->context.twin));
    twin_centroid_ = twin_->Centroid();
  }
  if (ctx->context.video) {
    video_ = std::shared_ptr<VideoSource>(std::move(ctx->context.video));
    video_path_ = ctx->video_path;
  }
  if (job) job->SetProgress(0.8);
}

Status Session::Relink(LoadProblem::Kind kind, const std::string& new_path) {
  // Stored in the project (audited, undoable) as `twinlabel relink` does, so every command opens the new path.
  const RelinkTarget target = kind == LoadProblem::Kind::kVideo  ? RelinkTarget::kVideo
                              : kind == LoadProblem::Kind::kTwin ? RelinkTarget::kTwin
                                                                 : RelinkTarget::kCalibration;
  if (auto stored = RelinkSequence(*store_, *history_, sequence_.id, target, new_path); !stored.ok())
    return stored.status();
  // The sequence again, as every command opens it now (the relinked path, a relinked calibration's camera).
  auto sequence = store_->GetSequence(sequence_.id);
  if (!sequence.ok()) return sequence.status();
  sequence_ = *sequence;
  for (SequenceRecord& r : sequences_)
    if (r.id == sequence_.id) r = sequence_;
  LoadAssets(nullptr);
  RefreshWorkingPose();
  for (const LoadProblem& p : problems_)
    if (p.kind == kind) return Status::Error(p.message);
  return Status::Ok();
}

Status Session::Reload() {
  if (sequence_.id == 0) return Status::Ok();
  auto keyframes = store_->ListKeyframes(sequence_.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store_->ReadFramePoses(sequence_.id);
  if (!poses.ok()) return poses.status();
  keyframes_.clear();
  for (KeyframeRecord& k : *keyframes) keyframes_[k.frame] = std::move(k);
  frame_poses_.clear();
  for (FramePose& p : *poses) frame_poses_[p.frame] = std::move(p);
  ++poses_revision_;
  auto gaps = store_->ReadTrackGaps(sequence_.id);
  if (!gaps.ok()) return gaps.status();
  gaps_ = std::move(*gaps);
  if (auto c = ReloadContours(); !c.ok()) return c.status();
  RefreshWorkingPose();
  return ReloadAnomalies();
}

StatusOr<std::optional<int64_t>> Session::ReloadContours() {
  std::map<int64_t, std::vector<ObservedContour>> read;
  if (sequence_.id != 0) {
    auto list = store_->ListObservedContours(sequence_.id);
    if (!list.ok()) return list.status();
    for (ObservedContour& c : *list) read[c.frame].push_back(std::move(c));
  }
  // The first frame whose list differs (by ids, structures, points and closed flags).
  auto same = [](const std::vector<ObservedContour>& a, const std::vector<ObservedContour>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].id != b[i].id || a[i].structure != b[i].structure || a[i].closed != b[i].closed ||
          a[i].points_px != b[i].points_px)
        return false;
    return true;
  };
  std::optional<int64_t> changed;
  for (const auto& [frame, list] : read)
    if (auto it = contours_.find(frame); it == contours_.end() || !same(it->second, list)) {
      changed = frame;
      break;
    }
  for (const auto& [frame, list] : contours_)
    if (!read.count(frame) && (!changed || frame < *changed)) {
      changed = frame;
      break;
    }
  contours_ = std::move(read);
  ++contours_revision_;
  return changed;
}

const std::vector<ObservedContour>& Session::FrameContours(int64_t frame) const {
  static const std::vector<ObservedContour> kNone;
  auto it = contours_.find(frame);
  return it == contours_.end() ? kNone : it->second;
}

StatusOr<int64_t> Session::AddContour(ObservedContour contour) {
  if (sequence_.id == 0) return Status::Error("no sequence: add one in the project panel first");
  contour.id = 0;
  contour.sequence_id = sequence_.id;
  contour.frame = frame_;
  auto command = MakeAddContour(contour);
  ObservedContourCommand* added = command.get();
  Status s = history_->Apply(std::move(command));
  // On success the stack owns the command (it outlives this call); on failure nothing was recorded.
  const int64_t id = s.ok() ? added->contour_id() : 0;
  if (auto c = ReloadContours(); !c.ok() && s.ok()) return c.status();
  if (!s.ok()) return s;
  return id;
}

Status Session::EditContour(const ObservedContour& contour) {
  Status s = history_->Apply(MakeEditContour(contour));
  if (auto c = ReloadContours(); !c.ok() && s.ok()) return c.status();
  return s;
}

Status Session::DeleteContour(int64_t contour_id) {
  Status s = history_->Apply(MakeDeleteContour(contour_id));
  if (auto c = ReloadContours(); !c.ok() && s.ok()) return c.status();
  return s;
}

std::optional<int64_t> Session::NextGap(int64_t frame) const {
  for (const TrackGap& g : gaps_)
    if (g.first > frame) return g.first;
  return std::nullopt;
}

std::optional<int64_t> Session::PrevGap(int64_t frame) const {
  std::optional<int64_t> out;
  for (const TrackGap& g : gaps_)
    if (g.first < frame) out = g.first;
  return out;
}

StatusOr<bool> Session::ReloadIfChangedElsewhere() {
  if (editing_) return false;
  auto changed = store_->ChangedElsewhere();
  if (!changed.ok()) return changed.status();
  if (!*changed) return false;
  if (Status s = Reload(); !s.ok()) return s;
  return true;
}

Status Session::ReloadAnomalies() {
  if (sequence_.id == 0) return Status::Ok();
  auto flags = store_->ListAnomalies(sequence_.id);
  if (!flags.ok()) return flags.status();
  anomalies_ = std::move(*flags);
  return Status::Ok();
}

StatusOr<AnomalyCheckResult> Session::RunCheck() {
  if (sequence_.id == 0) return Status::Error("no sequence is open");
  auto result = RunAnomalyCheck(*store_, sequence_);
  if (!result.ok()) return result.status();
  if (Status s = ReloadAnomalies(); !s.ok()) return s;
  return result;
}

StatusOr<std::vector<KeyframeSuggestion>> Session::KeyframeSuggestions() const {
  if (sequence_.id == 0) return Status::Error("no sequence is open");
  auto samples = LoadPoseSamples(*store_, sequence_);
  if (!samples.ok()) return samples.status();
  std::vector<KeyframeSuggestion> out = SuggestKeyframes(*samples, frame_count());
  std::sort(out.begin(), out.end(),
            [](const KeyframeSuggestion& a, const KeyframeSuggestion& b) { return a.frame < b.frame; });
  return out;
}

std::vector<FrameSpan> Session::WeakSpans() const { return WeakPoseSpans(frame_poses_, keyframes_); }

Status Session::ReviewFlag(int64_t anomaly_id, ReviewState state, const std::string& note) {
  Status s = history_->Apply(MakeReviewAnomaly(sequence_.id, anomaly_id, state, note));
  if (Status r = ReloadAnomalies(); !r.ok() && s.ok()) return r;
  return s;
}

std::optional<Rigid3> Session::StoredPose(int64_t frame) const {
  if (auto k = keyframes_.find(frame); k != keyframes_.end()) return k->second.cam_from_twin;
  if (auto p = frame_poses_.find(frame); p != frame_poses_.end()) return p->second.cam_from_twin;
  return std::nullopt;
}

std::optional<int64_t> Session::PrevKeyframe(int64_t frame) const {
  auto it = keyframes_.lower_bound(frame);
  if (it == keyframes_.begin()) return std::nullopt;
  return std::prev(it)->first;
}

std::optional<int64_t> Session::NextKeyframe(int64_t frame) const {
  auto it = keyframes_.upper_bound(frame);
  if (it == keyframes_.end()) return std::nullopt;
  return it->first;
}

void Session::SetFrame(int64_t frame) {
  const int64_t count = frame_count();
  frame_ = std::clamp<int64_t>(frame, 0, std::max<int64_t>(count - 1, 0));
  RefreshWorkingPose();
}

void Session::RefreshWorkingPose() {
  if (editing_) return;
  if (auto d = drafts_.find(frame_); d != drafts_.end()) {
    pose_ = d->second;
    origin_ = PoseOrigin::kDraft;
  } else if (auto k = keyframes_.find(frame_); k != keyframes_.end()) {
    pose_ = k->second.cam_from_twin;
    origin_ = PoseOrigin::kKeyframe;
  } else if (auto p = frame_poses_.find(frame_); p != frame_poses_.end()) {
    pose_ = p->second.cam_from_twin;
    origin_ = PoseOrigin::kStored;
  } else {
    origin_ = PoseOrigin::kNone;
    // Show the nearest keyframe's pose as a starting point; else keep the previous pose; else fit the view.
    std::optional<int64_t> near = PrevKeyframe(frame_);
    if (!near) near = NextKeyframe(frame_);
    if (near) pose_ = keyframes_.at(*near).cam_from_twin;
    else if (!has_pose_ && twin_ && has_camera())
      pose_ = FitView(*twin_, Rigid3(), camera_.WithoutDistortion(), 0.5);
    else if (!has_pose_) return;
  }
  has_pose_ = true;
}

void Session::BeginPoseEdit() {
  if (editing_) return;
  editing_ = true;
  edit_before_ = pose_;
  // The first pose edit on a frame that is not a keyframe opens the work on it (labelling/keyframe_timing.h).
  if (!keyframes_.count(frame_) && opened_frames_.insert({sequence_.id, frame_}).second && !store_->read_only())
    (void)store_->RecordEvent(kOpenFrameAction, FrameTarget(sequence_.id, frame_), "{}");
}

void Session::UpdatePoseEdit(const Rigid3& cam_from_twin) {
  if (!editing_) BeginPoseEdit();
  pose_ = cam_from_twin;
  has_pose_ = true;
}

// A pose the user aligned on a frame that is not a keyframe yet: kept in the session (not in the store) but
// undone and redone through the same stack as the store edits.
class DraftPoseCommand : public EditCommand {
 public:
  DraftPoseCommand(Session* session, int64_t frame, std::optional<Rigid3> before, std::optional<Rigid3> after,
                   std::string label)
      : session_(session), frame_(frame), before_(before), after_(after), label_(std::move(label)) {}
  std::string Label() const override { return label_; }
  Status Apply(ProjectStore&) override {
    session_->SetDraft(frame_, after_);
    return Status::Ok();
  }
  Status Revert(ProjectStore&) override {
    session_->SetDraft(frame_, before_);
    return Status::Ok();
  }

 private:
  Session* session_;
  int64_t frame_;
  std::optional<Rigid3> before_, after_;
  std::string label_;
};

void Session::SetDraft(int64_t frame, const std::optional<Rigid3>& pose) {
  if (pose) drafts_[frame] = *pose;
  else drafts_.erase(frame);
  if (frame != frame_) SetFrame(frame);
  else RefreshWorkingPose();
}

std::optional<int64_t> Session::SyncKeyframes() {
  auto list = store_->ListKeyframes(sequence_.id);
  if (!list.ok()) return std::nullopt;
  std::map<int64_t, KeyframeRecord> fresh;
  for (KeyframeRecord& k : *list) fresh[k.frame] = std::move(k);
  ++poses_revision_;
  std::optional<int64_t> changed;
  auto differs = [](const KeyframeRecord& a, const KeyframeRecord& b) {
    return !a.cam_from_twin.IsApprox(b.cam_from_twin, 1e-12, 1e-9) || a.note != b.note || a.phase != b.phase;
  };
  for (const auto& [f, k] : fresh) {
    auto old = keyframes_.find(f);
    if (old == keyframes_.end() || differs(old->second, k)) { changed = f; break; }
  }
  for (const auto& [f, k] : keyframes_)
    if (!fresh.count(f) && (!changed || f < *changed)) { changed = f; break; }
  keyframes_ = std::move(fresh);
  return changed;
}

Status Session::ApplyStep(const std::string& label, std::vector<std::unique_ptr<EditCommand>> commands) {
  // All or nothing, in one transaction: a failing command leaves none of the step's edits behind.
  Status status = history_->ApplyGroup(label, std::move(commands));
  SyncKeyframes();
  RefreshWorkingPose();
  return status;
}

Status Session::EndPoseEdit(const std::string& label) {
  if (!editing_) return Status::Ok();
  editing_ = false;
  const Rigid3 before = edit_before_, after = pose_;
  const int64_t f = frame_;
  if (before.IsApprox(after, 1e-12, 1e-12)) return Status::Ok();
  std::vector<std::unique_ptr<EditCommand>> commands;
  if (keyframes_.count(f)) {
    commands.push_back(MakeEditKeyframePose(sequence_.id, f, after));
  } else {
    std::optional<Rigid3> draft_before;
    if (auto d = drafts_.find(f); d != drafts_.end()) draft_before = d->second;
    commands.push_back(std::make_unique<DraftPoseCommand>(this, f, draft_before, after, label));
  }
  Status s = ApplyStep(label, std::move(commands));
  if (!s.ok()) {
    pose_ = before;
    RefreshWorkingPose();
  }
  return s;
}

Status Session::SetPose(const Rigid3& cam_from_twin, const std::string& label) {
  BeginPoseEdit();
  UpdatePoseEdit(cam_from_twin);
  return EndPoseEdit(label);
}

Status Session::ToggleKeyframe(const std::string& note, SurgicalPhase phase) {
  if (sequence_.id == 0) return Status::Error("no sequence: add one in the project panel first");
  if (!has_pose_) return Status::Error("no pose to store: load a twin first");
  if (editing_) {
    if (Status s = EndPoseEdit("align twin"); !s.ok()) return s;
  }
  const int64_t f = frame_;
  std::vector<std::unique_ptr<EditCommand>> commands;
  if (keyframes_.count(f)) {
    commands.push_back(MakeRemoveKeyframe(sequence_.id, f));
    return ApplyStep("remove keyframe " + std::to_string(f), std::move(commands));
  }
  commands.push_back(MakeSetKeyframe(sequence_.id, f, pose_, PoseSource::kManual));
  if (!note.empty()) commands.push_back(MakeSetKeyframeNote(sequence_.id, f, note));
  if (phase != SurgicalPhase::kNone) commands.push_back(MakeSetKeyframePhase(sequence_.id, f, phase));
  // The draft becomes the keyframe (and comes back on undo).
  if (auto d = drafts_.find(f); d != drafts_.end())
    commands.push_back(std::make_unique<DraftPoseCommand>(this, f, d->second, std::nullopt, "keyframe from draft"));
  return ApplyStep("add keyframe " + std::to_string(f), std::move(commands));
}

Status Session::SetKeyframePose(const Rigid3& cam_from_twin, PoseSource source, const std::string& label) {
  if (sequence_.id == 0) return Status::Error("no sequence: add one in the project panel first");
  if (editing_) {
    if (Status s = EndPoseEdit("align twin"); !s.ok()) return s;
  }
  const int64_t f = frame_;
  std::vector<std::unique_ptr<EditCommand>> commands;
  commands.push_back(MakeSetKeyframe(sequence_.id, f, cam_from_twin, source));
  if (auto d = drafts_.find(f); d != drafts_.end())
    commands.push_back(std::make_unique<DraftPoseCommand>(this, f, d->second, std::nullopt, "keyframe from draft"));
  return ApplyStep(label, std::move(commands));
}

Status Session::EditKeyframeInfo(const std::string& note, SurgicalPhase phase) {
  auto k = keyframes_.find(frame_);
  if (k == keyframes_.end()) return Status::Error("frame " + std::to_string(frame_) + " is not a keyframe");
  std::vector<std::unique_ptr<EditCommand>> commands;
  if (note != k->second.note) commands.push_back(MakeSetKeyframeNote(sequence_.id, frame_, note));
  if (phase != k->second.phase) commands.push_back(MakeSetKeyframePhase(sequence_.id, frame_, phase));
  if (commands.empty()) return Status::Ok();
  return ApplyStep("keyframe note", std::move(commands));
}

Status Session::Undo() {
  if (editing_) {
    if (Status s = EndPoseEdit("align twin"); !s.ok()) return s;
  }
  Status s = history_->Undo();
  if (auto changed = SyncKeyframes(); changed && *changed != frame_) SetFrame(*changed);
  // A contour edit may have been undone: show its frame. A read error shows at the next Reload.
  if (auto contours = ReloadContours(); contours.ok() && *contours && **contours != frame_) SetFrame(**contours);
  RefreshWorkingPose();
  // A review may have been undone. A read error is not this edit's failure: it shows at the next Reload.
  (void)ReloadAnomalies();
  return s;
}

Status Session::Redo() {
  if (editing_) {
    if (Status s = EndPoseEdit("align twin"); !s.ok()) return s;
  }
  Status s = history_->Redo();
  if (auto changed = SyncKeyframes(); changed && *changed != frame_) SetFrame(*changed);
  // A contour edit may have been undone: show its frame. A read error shows at the next Reload.
  if (auto contours = ReloadContours(); contours.ok() && *contours && **contours != frame_) SetFrame(**contours);
  RefreshWorkingPose();
  // A review may have been undone. A read error is not this edit's failure: it shows at the next Reload.
  (void)ReloadAnomalies();
  return s;
}

}  // namespace twinlabel
