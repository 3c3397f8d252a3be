#include "labelling/track_output.h"

#include "labelling/track_job.h"

namespace twinlabel {

Status WriteTrackTaskOutput(ProjectStore& store, int64_t sequence_id, const TrackTaskOutput& output) {
  return store.RunInTransaction([&]() -> Status {
    for (PoseSource s : {PoseSource::kTrackedForward, PoseSource::kTrackedBackward, PoseSource::kFused,
                         PoseSource::kInterpolated}) {
      StatusOr<int64_t> removed = store.DeleteFramePoses(sequence_id, output.clear_first, output.clear_last, s);
      if (!removed.ok()) return removed.status();
    }
    if (!output.poses.empty()) {
      if (Status s = store.WriteFramePoses(sequence_id, output.poses, "track"); !s.ok()) return s;
    }
    if (!output.arrivals.empty()) {
      if (Status s = store.WriteTrackArrivals(sequence_id, output.arrivals); !s.ok()) return s;
    }
    if (output.clear_first <= output.clear_last) {
      if (Status s = store.ReplaceTrackGaps(sequence_id, output.clear_first, output.clear_last, output.gaps); !s.ok())
        return s;
    }
    if (output.whole) return store.SetSetting(TrackSignatureKey(sequence_id, output.task), output.signature);
    return Status::Ok();
  });
}

}  // namespace twinlabel
