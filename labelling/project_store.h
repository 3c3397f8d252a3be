#pragma once
// The project store: one SQLite file (*.twinlabel) holding sequences, twins, keyframes, per-frame poses with
// provenance and quality, anomaly flags and an append-only audit log. WAL mode, so a reader (the GUI) can read
// while a tracking job writes; every edit is one transaction that also writes its audit row.
// Poses are cam_from_twin (OpenCV camera frame, mm); frames are 0-based decoded indices.
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "labelling/keyframe_proposals.h"
#include "labelling/observed_contour.h"
#include "labelling/project_types.h"

struct sqlite3;

namespace twinlabel {

enum class OpenMode {
  kReadWrite,  // falls back to read-only when the file is not writable (read_only() then says why)
  kReadOnly,
};

// One open project file. Thread-safe: calls are serialised on one connection; for truly parallel readers open a
// second ProjectStore on the same file. Expected failures (read-only file, locked, NaN pose, unknown sequence)
// come back as Status with a message for the user; nothing is written when a call fails.
class ProjectStore {
 public:
  // Schema version written by this build (PRAGMA user_version).
  static int SchemaVersion();

  // Makes a new project file; fails when `path` exists.
  static StatusOr<std::unique_ptr<ProjectStore>> Create(const std::string& path);
  // Opens an existing project, migrating an older schema forward (a copy of the old file is kept as
  // "<path>.v<N>.bak"). Non-project files and newer schemas are refused and left untouched.
  static StatusOr<std::unique_ptr<ProjectStore>> Open(const std::string& path,
                                                      OpenMode mode = OpenMode::kReadWrite);
  ~ProjectStore();
  ProjectStore(const ProjectStore&) = delete;
  ProjectStore& operator=(const ProjectStore&) = delete;

  const std::string& path() const { return path_; }
  bool read_only() const { return read_only_; }
  // Why the store is read-only ("opened read-only", "the file is not writable"), empty when writable.
  const std::string& read_only_reason() const { return read_only_reason_; }
  // Author recorded in keyframes and the audit log: set_author, else setting "author", else $USER.
  const std::string& author() const { return author_; }
  void set_author(const std::string& author) { author_ = author; }

  // A path as stored: relative to the project file's folder (input: absolute or relative to the cwd).
  std::string RelativePath(const std::string& path) const;
  // A stored path made absolute (lexically normalised).
  std::string ResolvePath(const std::string& stored) const;

  // Runs `body` in ONE transaction: store calls inside it join it (as savepoints); an error Status or an
  // exception from `body` rolls everything back. Used for whole undo groups and batch imports.
  Status RunInTransaction(const std::function<Status()>& body);

  // True when another connection (another process, e.g. `twinlabel track` beside the GUI) has committed a change
  // to the project since the previous call or since open; the caller then re-reads what it shows. One PRAGMA.
  StatusOr<bool> ChangedElsewhere();

  // Project settings (author, thresholds ...): audited.
  Status SetSetting(const std::string& key, const std::string& value);
  // UI state (last frame, zoom ...): stored as setting "ui.<key>", not audited.
  Status SetUiState(const std::string& key, const std::string& value);
  StatusOr<std::optional<std::string>> GetSetting(const std::string& key) const;
  StatusOr<std::map<std::string, std::string>> Settings() const;

  // Twins. description_path may be absolute or cwd-relative; it is stored relative to the project.
  StatusOr<int64_t> AddTwin(const TwinRecord& twin);
  StatusOr<std::vector<TwinRecord>> ListTwins() const;
  StatusOr<TwinRecord> GetTwin(int64_t twin_id) const;
  // Display state of structure `index` (colour RGB 0-1, opacity 0-1, visibility); audited.
  Status SetStructureDisplay(int64_t twin_id, int index, const Eigen::Vector3f& color, float opacity, bool visible);
  // The twin's registration to the shape prototype (rigid, mm; nullopt clears it); audited.
  Status SetTwinPrototype(int64_t twin_id, const std::optional<Rigid3>& prototype_from_twin);

  // Sequences. Paths may be absolute or cwd-relative; they are stored relative to the project. An empty name
  // becomes the video's stem (made unique). Returns the new id.
  StatusOr<int64_t> AddSequence(const SequenceRecord& sequence);
  StatusOr<std::vector<SequenceRecord>> ListSequences() const;
  StatusOr<SequenceRecord> GetSequence(int64_t sequence_id) const;
  // By name or numeric id; an empty selector picks the only sequence (error when there are several or none).
  StatusOr<SequenceRecord> FindSequence(const std::string& selector) const;
  // Every sequence for an empty selector, else the one FindSequence picks (the commands that work on all by default).
  StatusOr<std::vector<SequenceRecord>> SelectSequences(const std::string& selector) const;
  // Replaces a sequence's calibration file (absolute or cwd-relative, stored relative; empty: none) and its
  // intrinsics (pixels, OpenCV distortion order, for the sequence's image size); audited with both states.
  Status SetSequenceCalibration(int64_t sequence_id, const std::string& calibration_path, double fx, double fy,
                                double cx, double cy, const std::vector<double>& dist);

  // Points a sequence at a moved video (absolute or cwd-relative, stored relative); audited with both paths.
  // labelling/relink.h checks the file first.
  [[nodiscard]] Status SetSequenceVideo(int64_t sequence_id, const std::string& video_path);
  // Points a twin at its moved description (twin.json, mesh folder or file; stored relative); audited.
  [[nodiscard]] Status SetTwinDescription(int64_t twin_id, const std::string& description_path);

  // The right view of a stereo sequence (labelling/sequence_stereo.h checks the files before calling this).
  // Inserts or replaces; paths may be absolute or cwd-relative and are stored relative to the project; audited.
  Status SetSequenceStereo(const SequenceStereoRecord& stereo);
  // The stored record (paths as stored, relative: ResolvePath them), or nullopt for a mono sequence.
  StatusOr<std::optional<SequenceStereoRecord>> GetSequenceStereo(int64_t sequence_id) const;

  // Keyframes (the experts' poses).
  StatusOr<std::optional<KeyframeRecord>> GetKeyframe(int64_t sequence_id, int64_t frame) const;
  StatusOr<std::vector<KeyframeRecord>> ListKeyframes(int64_t sequence_id) const;
  // Inserts or replaces one keyframe; the audit row (`action`) holds the previous and new record.
  Status PutKeyframe(const KeyframeRecord& keyframe, const std::string& action = "set_keyframe");
  // Removes a keyframe (no error when absent: nothing is written).
  Status DeleteKeyframe(int64_t sequence_id, int64_t frame, const std::string& action = "remove_keyframe");
  // Inserts or replaces many keyframes in one transaction with one audit row naming `origin` (e.g. a file).
  // Returns how many existed before and were replaced.
  StatusOr<int64_t> ImportKeyframes(int64_t sequence_id, const std::vector<KeyframeRecord>& keyframes,
                                    const std::string& origin);

  // Per-frame computed poses. THE bulk write for tracking: all `poses` in ONE transaction (insert or replace by
  // frame) with one audit row summarising the batch. Any NaN/inf pose, negative frame or frame beyond the
  // sequence rejects the whole batch.
  Status WriteFramePoses(int64_t sequence_id, const std::vector<FramePose>& poses,
                         const std::string& action = "write_frame_poses");
  // Poses of frames first..last (inclusive), ordered by frame.
  StatusOr<std::vector<FramePose>> ReadFramePoses(int64_t sequence_id, int64_t first = 0,
                                                  int64_t last = std::numeric_limits<int64_t>::max()) const;
  StatusOr<std::optional<FramePose>> ReadFramePose(int64_t sequence_id, int64_t frame) const;
  // Deletes the poses of frames first..last (only those of `only` when given); returns the count removed.
  StatusOr<int64_t> DeleteFramePoses(int64_t sequence_id, int64_t first, int64_t last,
                                     std::optional<PoseSource> only = std::nullopt);
  StatusOr<int64_t> CountFramePoses(int64_t sequence_id) const;
  // Track arrivals at keyframes (see TrackArrival): insert or replace by (keyframe, from_keyframe), in one
  // transaction; the tracking job writes them with the interval's poses.
  Status WriteTrackArrivals(int64_t sequence_id, const std::vector<TrackArrival>& arrivals);
  // Every arrival of the sequence, ordered by keyframe then from_keyframe (stale ones included: callers keep
  // those whose from_keyframe is still the neighbouring keyframe).
  StatusOr<std::vector<TrackArrival>> ReadTrackArrivals(int64_t sequence_id) const;

  // Tracking gaps (see TrackGap): deletes the stored gaps that overlap [first, last] and inserts `gaps` (each
  // within the range), in one transaction with one audit row. The tracking job writes them with a task's poses.
  Status ReplaceTrackGaps(int64_t sequence_id, int64_t first, int64_t last, const std::vector<TrackGap>& gaps);
  // Gaps overlapping [first, last], ordered by first frame.
  StatusOr<std::vector<TrackGap>> ReadTrackGaps(int64_t sequence_id, int64_t first = 0,
                                                int64_t last = std::numeric_limits<int64_t>::max()) const;

  // Observed contours (schema v5, labelling/observed_contour.h). AddObservedContour checks the contour (points,
  // frame within the sequence, structure a name of the sequence's twin) and inserts it with a new id, or with
  // contour.id when that is set (an undo restoring a deleted contour); returns the id. Audited with the record.
  StatusOr<int64_t> AddObservedContour(const ObservedContour& contour, const std::string& action = "add_contour");
  // Rewrites the structure, points and closed flag of the stored contour `contour.id` (same checks); audited with
  // the previous and new record. An error when there is no such contour.
  Status UpdateObservedContour(const ObservedContour& contour, const std::string& action = "edit_contour");
  // Deletes a contour by id (an error when there is none); audited with the removed record.
  Status DeleteObservedContour(int64_t contour_id, const std::string& action = "delete_contour");
  StatusOr<std::optional<ObservedContour>> GetObservedContour(int64_t contour_id) const;
  // Contours of frames first..last (inclusive), ordered by frame then id.
  StatusOr<std::vector<ObservedContour>> ListObservedContours(
      int64_t sequence_id, int64_t first = 0, int64_t last = std::numeric_limits<int64_t>::max()) const;

  // Keyframe proposals (schema v6, labelling/keyframe_proposals.h). AddKeyframeProposals inserts them (new ids,
  // state pending, author the store's) in one transaction with one audit row; a pending proposal of the same frame
  // is replaced (it is rejected with the note "superseded"). Returns the new ids. Frames must lie in the sequence
  // and poses be finite.
  StatusOr<std::vector<int64_t>> AddKeyframeProposals(const std::vector<KeyframeProposalRecord>& proposals);
  StatusOr<std::optional<KeyframeProposalRecord>> GetKeyframeProposal(int64_t proposal_id) const;
  // Proposals of a sequence (0: of every sequence), ordered by sequence then frame; only those in `state` if given.
  StatusOr<std::vector<KeyframeProposalRecord>> ListKeyframeProposals(
      int64_t sequence_id = 0, std::optional<ProposalState> state = std::nullopt) const;
  // Sets a proposal's state and note (author: the store's); audited with the previous and new record. Error when
  // there is no such proposal.
  Status SetKeyframeProposalState(int64_t proposal_id, ProposalState state, const std::string& note,
                                  const std::string& action = "review_proposal");

  // Anomaly flags. ReplaceAnomalies drops the sequence's OPEN flags and adds `anomalies` (reviewed flags stay),
  // in one transaction; returns the new ids.
  StatusOr<std::vector<int64_t>> ReplaceAnomalies(int64_t sequence_id, const std::vector<AnomalyRecord>& anomalies);
  StatusOr<std::vector<int64_t>> AddAnomalies(int64_t sequence_id, const std::vector<AnomalyRecord>& anomalies);
  StatusOr<std::vector<AnomalyRecord>> ListAnomalies(int64_t sequence_id) const;
  // Sets a flag's review state and note (author: the store's). reviewed_digest: the digest of the poses the review
  // saw (labelling/review_digest.h); nullopt = the poses stored now under the flag's frames ("" for kOpen).
  Status ReviewAnomaly(int64_t anomaly_id, ReviewState state, const std::string& note,
                       const std::optional<std::string>& reviewed_digest = std::nullopt);
  // Rewrites every field of the stored flag `anomaly.id` but its sequence and created_at (modified_at: now), with
  // an audit row `action` holding the previous and new record. Used by the anomaly check (re-opening a flag).
  Status UpdateAnomaly(const AnomalyRecord& anomaly, const std::string& action);
  // The digest of the poses stored now under frames first..last (see labelling/review_digest.h).
  StatusOr<std::string> PoseDigestOf(int64_t sequence_id, int64_t first, int64_t last) const;

  // Appends an audit row that changes nothing in the document: an event of the workstation, e.g. when an expert
  // opened a frame or a proposal (labelling/keyframe_timing.h). detail_json: a JSON value ("null" for none).
  Status RecordEvent(const std::string& action, const std::string& target, const std::string& detail_json = "null");

  // Audit rows with id > after_id, oldest first (limit 0 = all).
  StatusOr<std::vector<AuditEntry>> ReadAudit(int64_t after_id = 0, int64_t limit = 0) const;
  // The id of the newest audit row (0 when none). Every change of the document adds one, so an unchanged id means
  // an unchanged project (used by `twinlabel batch` to skip up-to-date work).
  StatusOr<int64_t> LastAuditId() const;

  // Counts per sequence, for `twinlabel info`.
  StatusOr<std::vector<SequenceSummary>> Summarise() const;

 private:
  ProjectStore() = default;
  static StatusOr<std::unique_ptr<ProjectStore>> Connect(const std::string& path, bool read_only,
                                                         const std::string& reason);
  // Error unless writable; `what` names the refused action.
  Status CheckWritable(const std::string& what) const;
  // Appends one audit row (inside the caller's transaction). Throws sqlite::SqliteError.
  void Audit(const std::string& action, const std::string& target, const std::string& before_json,
             const std::string& after_json);
  SequenceRecord LoadSequence(int64_t sequence_id) const;  // throws when absent
  // Throws a user error when `contour` cannot be stored in its sequence (see AddObservedContour).
  void CheckContourFits(const ObservedContour& contour) const;
  std::vector<int64_t> InsertAnomalies(int64_t sequence_id, const std::vector<AnomalyRecord>& anomalies);

  sqlite3* db_ = nullptr;
  std::string path_;
  std::string folder_;
  bool read_only_ = false;
  std::string read_only_reason_;
  std::string author_;
  int depth_ = 0;  // transaction nesting
  int64_t seen_data_version_ = 0;  // PRAGMA data_version when ChangedElsewhere last looked
  mutable std::recursive_mutex mutex_;
};

// Current time as ISO 8601 UTC with milliseconds, e.g. "2025-01-31T12:00:00.123Z".
std::string NowIso8601();

}  // namespace twinlabel
