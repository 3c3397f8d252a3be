#include "session/navigation.h"

#include <algorithm>
#include <cstdio>

#include "labelling/review_queue.h"

namespace twinlabel {
namespace {

const char* Noun(NavTarget target) {
  switch (target) {
    case NavTarget::kKeyframe: return "keyframe";
    case NavTarget::kSuggestion: return "keyframe suggestion";
    case NavTarget::kWeakSpan: return "weak (interpolated or low-confidence) span";
    case NavTarget::kGap: return "tracking gap";
    case NavTarget::kFlag: return "open flag";
  }
  return "target";
}

}  // namespace

StatusOr<NavigationStep> FindNavigationStep(const Session& s, NavTarget target, bool forward) {
  const int64_t f = s.frame();
  NavigationStep step;
  switch (target) {
    case NavTarget::kKeyframe:
      step.frame = forward ? s.NextKeyframe(f) : s.PrevKeyframe(f);
      if (step.frame) step.message = "keyframe at frame " + std::to_string(*step.frame);
      break;
    case NavTarget::kSuggestion: {
      StatusOr<std::vector<KeyframeSuggestion>> suggestions = s.KeyframeSuggestions();
      if (!suggestions.ok()) return suggestions.status();
      const KeyframeSuggestion* pick = nullptr;
      for (const KeyframeSuggestion& k : *suggestions) {
        if (forward && k.frame > f) { pick = &k; break; }
        if (!forward && k.frame < f) pick = &k;
      }
      if (pick) {
        step.frame = pick->frame;
        char score[32];
        std::snprintf(score, sizeof score, "%.2f", pick->score);
        std::string reason = pick->reason;  // "long_interval" -> "long interval"
        std::replace(reason.begin(), reason.end(), '_', ' ');
        step.message = "suggested keyframe at frame " + std::to_string(pick->frame) + ": " + reason + " (score " +
                       score + ", " + std::to_string(suggestions->size()) + " suggestions)";
      }
      break;
    }
    case NavTarget::kWeakSpan:
      if (auto span = NextSpan(s.WeakSpans(), f, forward)) {
        step.frame = span->first;
        step.message = span->reason + " frames " + std::to_string(span->first) + "-" + std::to_string(span->last);
      }
      break;
    case NavTarget::kGap:
      step.frame = forward ? s.NextGap(f) : s.PrevGap(f);
      if (step.frame) step.message = "tracking gap at frame " + std::to_string(*step.frame);
      break;
    case NavTarget::kFlag:
      if (auto flag = NextFlag(ReviewQueue(s.anomalies()), f, forward)) {
        step.frame = flag->first;
        step.message = AnomalyTypeLabel(flag->type) + " at frame " + std::to_string(flag->first);
      } else {
        step.message = "no open flags (Review: Run check)";
      }
      return step;
  }
  if (!step.frame)
    step.message = std::string("no ") + Noun(target) + (forward ? " after" : " before") + " this frame";
  return step;
}

}  // namespace twinlabel
