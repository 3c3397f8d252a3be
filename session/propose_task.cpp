#include "session/propose_task.h"

#include <map>

namespace twinlabel {

StatusOr<TaskHandle> StartProposeTask(TaskManager& tasks, const std::string& project_path, int64_t sequence_id,
                                      const ProposalFrameSelection& selection, const ProposeOptions& options,
                                      TaskManager::FollowUp on_done) {
  if (tasks.Running(kProposeTask)) return Status::Error("proposing is already running (Jobs tab)");
  if (selection.every <= 0 && selection.frames.empty() && !selection.suggested)
    return Status::Error("nothing to propose: choose every N frames, a list of frames or the suggestions");
  return tasks.Launch(
      kProposeTask,
      [project_path, sequence_id, selection, options](Job& job) -> Status {
        // Its own connection: the UI keeps working on the project (SQLite serialises the writes).
        auto store = ProjectStore::Open(project_path);
        if (!store.ok()) return store.status();
        auto sequence = (*store)->GetSequence(sequence_id);
        if (!sequence.ok()) return sequence.status();
        auto frames = SelectProposalFrames(**store, *sequence, selection);
        if (!frames.ok()) return frames.status();
        if (frames->empty())
          return Status::Error(selection.suggested ? "no frame to propose: the sequence has no keyframe suggestion "
                                                     "left (choose every N frames instead)"
                                                   : "no frame to propose: every chosen frame is a keyframe already");
        auto outcomes = ProposeKeyframes(**store, *sequence, *frames, options, &job);
        if (!outcomes.ok()) return outcomes.status();
        std::map<std::string, int> by_grade;
        int failed = 0;
        for (const ProposeOutcome& o : *outcomes) {
          if (o.proposed) ++by_grade[o.proposal.grade];
          else ++failed;
        }
        std::string text = std::to_string(outcomes->size() - static_cast<size_t>(failed)) + " proposed (";
        const char* grades[] = {"high", "review", "not_trusted"};
        for (int g = 0; g < 3; ++g)
          text += std::string(g ? ", " : "") + std::to_string(by_grade[grades[g]]) + " " + grades[g];
        text += ")";
        if (failed > 0) text += ", " + std::to_string(failed) + " frame(s) without a proposal";
        job.SetStatusText(text);
        return Status::Ok();
      },
      std::move(on_done));
}

}  // namespace twinlabel
