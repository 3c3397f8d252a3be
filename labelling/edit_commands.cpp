#include "labelling/edit_commands.h"

#include <utility>

namespace twinlabel {
namespace {

std::string FrameText(int64_t frame) { return std::to_string(frame); }

Status NeedsKeyframe(const std::optional<KeyframeRecord>& k, int64_t frame) {
  if (k) return Status::Ok();
  return Status::Error("frame " + FrameText(frame) + " is not a keyframe");
}

}  // namespace

KeyframeCommand::KeyframeCommand(std::string label, std::string action, int64_t sequence_id, int64_t frame,
                                 Mutator mutate)
    : label_(std::move(label)),
      action_(std::move(action)),
      sequence_id_(sequence_id),
      frame_(frame),
      mutate_(std::move(mutate)) {}

Status KeyframeCommand::Write(ProjectStore& store, const std::optional<KeyframeRecord>& state,
                              const std::string& action) {
  if (state) return store.PutKeyframe(*state, action);
  return store.DeleteKeyframe(sequence_id_, frame_, action);
}

Status KeyframeCommand::Apply(ProjectStore& store) {
  if (!captured_) {
    StatusOr<std::optional<KeyframeRecord>> current = store.GetKeyframe(sequence_id_, frame_);
    if (!current.ok()) return current.status();
    std::optional<KeyframeRecord> next = *current;
    if (Status s = mutate_(next); !s.ok()) return s;
    if (next) {
      next->sequence_id = sequence_id_;
      next->frame = frame_;
    }
    before_ = *current;
    after_ = next;
    captured_ = true;
  }
  Status s = Write(store, after_, applied_once_ ? "redo:" + action_ : action_);
  if (s.ok()) applied_once_ = true;
  return s;
}

Status KeyframeCommand::Revert(ProjectStore& store) {
  if (!captured_) return Status::Error("cannot undo an edit that was never applied");
  return Write(store, before_, "undo:" + action_);
}

bool KeyframeCommand::MergeWith(const EditCommand& next) {
  const auto* other = dynamic_cast<const KeyframeCommand*>(&next);
  if (!other || !other->captured_ || !captured_) return false;
  if (other->sequence_id_ != sequence_id_ || other->frame_ != frame_ || other->action_ != action_) return false;
  after_ = other->after_;
  return true;
}

std::unique_ptr<KeyframeCommand> MakeSetKeyframe(int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin,
                                                 PoseSource source) {
  return std::make_unique<KeyframeCommand>(
      "Set keyframe " + FrameText(frame), "set_keyframe", sequence_id, frame,
      [cam_from_twin, source](std::optional<KeyframeRecord>& k) {
        if (!k) k = KeyframeRecord();
        k->cam_from_twin = cam_from_twin;
        k->source = source;
        k->author.clear();  // the store records its current author
        return Status::Ok();
      });
}

std::unique_ptr<KeyframeCommand> MakeRemoveKeyframe(int64_t sequence_id, int64_t frame) {
  return std::make_unique<KeyframeCommand>("Remove keyframe " + FrameText(frame), "remove_keyframe", sequence_id,
                                           frame, [frame](std::optional<KeyframeRecord>& k) {
                                             if (Status s = NeedsKeyframe(k, frame); !s.ok()) return s;
                                             k.reset();
                                             return Status::Ok();
                                           });
}

std::unique_ptr<KeyframeCommand> MakeEditKeyframePose(int64_t sequence_id, int64_t frame,
                                                      const Rigid3& cam_from_twin) {
  return std::make_unique<KeyframeCommand>("Move keyframe " + FrameText(frame), "edit_keyframe_pose", sequence_id,
                                           frame, [frame, cam_from_twin](std::optional<KeyframeRecord>& k) {
                                             if (Status s = NeedsKeyframe(k, frame); !s.ok()) return s;
                                             k->cam_from_twin = cam_from_twin;
                                             k->source = PoseSource::kManual;
                                             k->author.clear();
                                             return Status::Ok();
                                           });
}

std::unique_ptr<KeyframeCommand> MakeSetKeyframeNote(int64_t sequence_id, int64_t frame, const std::string& note) {
  return std::make_unique<KeyframeCommand>("Edit note of keyframe " + FrameText(frame), "set_keyframe_note",
                                           sequence_id, frame, [frame, note](std::optional<KeyframeRecord>& k) {
                                             if (Status s = NeedsKeyframe(k, frame); !s.ok()) return s;
                                             k->note = note;
                                             return Status::Ok();
                                           });
}

std::unique_ptr<KeyframeCommand> MakeSetKeyframePhase(int64_t sequence_id, int64_t frame, SurgicalPhase phase) {
  return std::make_unique<KeyframeCommand>("Set phase of keyframe " + FrameText(frame), "set_keyframe_phase",
                                           sequence_id, frame, [frame, phase](std::optional<KeyframeRecord>& k) {
                                             if (Status s = NeedsKeyframe(k, frame); !s.ok()) return s;
                                             k->phase = phase;
                                             return Status::Ok();
                                           });
}

}  // namespace twinlabel
