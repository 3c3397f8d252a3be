#pragma once
// The open project as the workstation sees it: the store, the selected sequence with its camera, twin and video,
// the poses and keyframes of that sequence, the current frame and its working pose, and the undo history.
// No ImGui and no GL here, so that it is tested like any library code. Poses are cam_from_twin (mm).
#include <cstdint>
#include <map>
#include <set>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "assets/video_source.h"
#include "core/camera_model.h"
#include "core/job.h"
#include "core/twin.h"
#include "labelling/anomaly_check.h"
#include "labelling/keyframe_suggestions.h"
#include "labelling/observed_contour.h"
#include "labelling/pose_spans.h"
#include "labelling/project_store.h"
#include "labelling/sequence_load.h"
#include "labelling/undo_stack.h"

namespace twinlabel {

// Where the pose shown at the current frame comes from.
enum class PoseOrigin { kNone, kKeyframe, kStored, kDraft };
const char* PoseOriginName(PoseOrigin origin);

class Session {
 public:
  // Opens a project and its first sequence (or `sequence`, a name or id) as every command does
  // (labelling/sequence_load.h, in its tolerant mode). Only a missing or broken project file fails; a missing video,
  // twin or calibration is reported in problems(). job (optional) gets progress/cancel.
  static StatusOr<std::unique_ptr<Session>> Open(const std::string& project_path, const std::string& sequence = "",
                                                 Job* job = nullptr);
  ~Session();

  ProjectStore& store() { return *store_; }
  const SequenceRecord& sequence() const { return sequence_; }
  const std::vector<SequenceRecord>& sequences() const { return sequences_; }
  // The camera of the sequence (with its distortion).
  const CameraModel& camera() const { return camera_; }
  bool has_camera() const { return camera_.width > 0; }
  const PatientTwin* twin() const { return twin_ ? twin_.get() : nullptr; }
  PatientTwin* mutable_twin() { return twin_ ? twin_.get() : nullptr; }
  // PatientTwin::Centroid() of the twin, computed once when it was loaded (it costs a sort of all edges; the
  // panels need it every frame as the rotation pivot). Zero without a twin.
  const Eigen::Vector3d& twin_centroid() const { return twin_centroid_; }
  // Shared with the decoder thread (VideoSource is thread-safe).
  std::shared_ptr<VideoSource> video() const { return video_; }
  // The file the video was opened from (empty when it could not be opened).
  const std::string& video_path() const { return video_path_; }
  const std::vector<LoadProblem>& problems() const { return problems_; }
  int64_t frame_count() const;
  double fps() const;

  // Relinks a missing video, calibration or twin to a new file: a stored, audited, undoable project edit
  // (labelling/relink.h, as `twinlabel relink`), after which the sequence is loaded again.
  Status Relink(LoadProblem::Kind kind, const std::string& new_path);

  // Re-reads keyframes and frame poses from the store (after a job wrote to it).
  Status Reload();
  // Reloads when another process (e.g. `twinlabel track` on the same project) has committed since the last look;
  // true when it did. Not during a pose edit (the next call after it sees the change).
  StatusOr<bool> ReloadIfChangedElsewhere();
  const std::map<int64_t, KeyframeRecord>& keyframes() const { return keyframes_; }
  const std::map<int64_t, FramePose>& frame_poses() const { return frame_poses_; }
  // Grows whenever the keyframes or frame poses were re-read (caches of figures derived from them key on it).
  uint64_t poses_revision() const { return poses_revision_; }
  // Spans tracking left without a pose (black or blank frames, the twin lost), ordered by first frame.
  const std::vector<TrackGap>& gaps() const { return gaps_; }
  // The first frame of the next (previous) gap after (before) `frame`.
  std::optional<int64_t> NextGap(int64_t frame) const;
  std::optional<int64_t> PrevGap(int64_t frame) const;
  // Keyframe pose, else stored frame pose of a frame.
  std::optional<Rigid3> StoredPose(int64_t frame) const;

  int64_t frame() const { return frame_; }
  // Moves to a frame (clamped); the working pose becomes that frame's draft, keyframe or stored pose, else the
  // working pose carries over from the previous frame.
  void SetFrame(int64_t frame);
  const Rigid3& pose() const { return pose_; }
  PoseOrigin pose_origin() const { return origin_; }
  bool has_pose() const { return has_pose_; }
  std::optional<int64_t> PrevKeyframe(int64_t frame) const;
  std::optional<int64_t> NextKeyframe(int64_t frame) const;

  // Pose edits: Begin, any number of Update (live, nothing stored), End = one undo step. On a keyframe the End
  // writes the keyframe through the store; elsewhere it makes a draft pose of the frame.
  void BeginPoseEdit();
  void UpdatePoseEdit(const Rigid3& cam_from_twin);
  Status EndPoseEdit(const std::string& label);
  bool editing() const { return editing_; }
  // Begin + Update + End.
  Status SetPose(const Rigid3& cam_from_twin, const std::string& label);
  // Adds a keyframe with the working pose at the current frame, or removes the keyframe there. One undo step.
  Status ToggleKeyframe(const std::string& note = "", SurgicalPhase phase = SurgicalPhase::kNone);
  // Makes the current frame a keyframe with `cam_from_twin` and provenance `source` (an accepted registration,
  // e.g. kRegisteredLearned), or replaces the pose and provenance of the keyframe there (note and phase kept); a
  // draft of the frame is dropped (and comes back on undo). One undo step.
  Status SetKeyframePose(const Rigid3& cam_from_twin, PoseSource source, const std::string& label);
  // Updates note/phase of the keyframe at the current frame. One undo step.
  Status EditKeyframeInfo(const std::string& note, SurgicalPhase phase);

  // Anomaly flags of the sequence (as stored; re-read by Reload, review edits, undo and redo).
  const std::vector<AnomalyRecord>& anomalies() const { return anomalies_; }
  // Runs the anomaly check over the stored poses (replaces the open flags, keeps reviewed ones); the result says
  // what it found (labelling/check_summary.h words it).
  StatusOr<AnomalyCheckResult> RunCheck();
  // Where a new keyframe would help most (labelling/keyframe_suggestions.h), from the stored poses, in frame order.
  StatusOr<std::vector<KeyframeSuggestion>> KeyframeSuggestions() const;
  // Interpolated or low-confidence spans of the poses held (labelling/pose_spans.h), in frame order.
  std::vector<FrameSpan> WeakSpans() const;
  // Sets the review state and note of a flag. One undo step.
  Status ReviewFlag(int64_t anomaly_id, ReviewState state, const std::string& note = "");

  // Observed contours of the sequence (labelling/observed_contour.h), by frame (each frame's ordered by id); re-read
  // by Reload, the contour edits below, undo and redo. contours_revision() grows with every re-read (caches of
  // figures computed from them key on it).
  const std::map<int64_t, std::vector<ObservedContour>>& contours() const { return contours_; }
  // The contours of one frame (empty when it has none).
  const std::vector<ObservedContour>& FrameContours(int64_t frame) const;
  uint64_t contours_revision() const { return contours_revision_; }
  // Contour edits through the undoable, audited commands of labelling/contour_commands.h, one undo step each.
  // AddContour stores a new contour of the current frame (its frame and sequence are set here) and returns its id.
  StatusOr<int64_t> AddContour(ObservedContour contour);
  // Rewrites the structure, points and closed flag of the stored contour `contour.id`.
  Status EditContour(const ObservedContour& contour);
  Status DeleteContour(int64_t contour_id);

  // The store's undo stack: every edit of this session is one of its steps (a drag = one step).
  UndoStack& history() { return *history_; }
  Status Undo();
  Status Redo();

  // UI state (frame, zoom ...) kept in the project (store setting "ui.<key>").
  Status SaveUiState(const std::string& key, const std::string& value);
  std::optional<std::string> UiState(const std::string& key) const;

 private:
  Session() = default;
  void LoadAssets(Job* job);
  std::string UiKey(const std::string& what) const;
  friend class DraftPoseCommand;
  // Sets or clears the draft pose of a frame (draft commands, applied through the undo stack).
  void SetDraft(int64_t frame, const std::optional<Rigid3>& pose);
  // Applies commands through the undo stack as one step, then re-reads the keyframes.
  Status ApplyStep(const std::string& label, std::vector<std::unique_ptr<EditCommand>> commands);
  // Re-reads the keyframes; returns the first frame whose keyframe changed, if any.
  std::optional<int64_t> SyncKeyframes();
  void RefreshWorkingPose();
  Status ReloadAnomalies();
  // Re-reads the contours; returns the first frame whose contours changed, if any.
  StatusOr<std::optional<int64_t>> ReloadContours();

  std::unique_ptr<ProjectStore> store_;
  std::vector<SequenceRecord> sequences_;
  SequenceRecord sequence_;
  CameraModel camera_;
  std::unique_ptr<PatientTwin> twin_;
  std::shared_ptr<VideoSource> video_;
  std::vector<LoadProblem> problems_;
  std::map<int64_t, KeyframeRecord> keyframes_;
  std::map<int64_t, FramePose> frame_poses_;
  std::vector<TrackGap> gaps_;
  std::string video_path_;
  Eigen::Vector3d twin_centroid_ = Eigen::Vector3d::Zero();
  std::vector<AnomalyRecord> anomalies_;
  std::map<int64_t, std::vector<ObservedContour>> contours_;
  uint64_t contours_revision_ = 0;
  uint64_t poses_revision_ = 0;
  std::map<int64_t, Rigid3> drafts_;
  int64_t frame_ = 0;
  Rigid3 pose_;
  bool has_pose_ = false;
  PoseOrigin origin_ = PoseOrigin::kNone;
  bool editing_ = false;
  Rigid3 edit_before_;
  std::unique_ptr<UndoStack> history_;
  std::set<std::pair<int64_t, int64_t>> opened_frames_;  // (sequence, frame) whose opening was recorded
};

}  // namespace twinlabel
