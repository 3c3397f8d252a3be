#include "ui/navigation.h"

#include <algorithm>
#include <cstdio>

#include "labelling/review_queue.h"
#include "ui/panels.h"

namespace twinlabel::ui {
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

bool Navigate(AppState& app, NavTarget target, bool forward) {
  if (!app.session) return false;
  Session& s = *app.session;
  const int64_t f = s.frame();
  std::optional<int64_t> to;
  std::string what;
  switch (target) {
    case NavTarget::kKeyframe:
      to = forward ? s.NextKeyframe(f) : s.PrevKeyframe(f);
      if (to) what = "keyframe at frame " + std::to_string(*to);
      break;
    case NavTarget::kSuggestion: {
      StatusOr<std::vector<KeyframeSuggestion>> suggestions = s.KeyframeSuggestions();
      if (!app.Report(suggestions.status())) return false;
      const KeyframeSuggestion* pick = nullptr;
      for (const KeyframeSuggestion& k : *suggestions) {
        if (forward && k.frame > f) { pick = &k; break; }
        if (!forward && k.frame < f) pick = &k;
      }
      if (pick) {
        to = pick->frame;
        char score[32];
        std::snprintf(score, sizeof score, "%.2f", pick->score);
        std::string reason = pick->reason;  // "long_interval" -> "long interval"
        std::replace(reason.begin(), reason.end(), '_', ' ');
        what = "suggested keyframe at frame " + std::to_string(pick->frame) + ": " + reason + " (score " + score +
               ", " + std::to_string(suggestions->size()) + " suggestions)";
      }
      break;
    }
    case NavTarget::kWeakSpan:
      if (auto span = NextSpan(s.WeakSpans(), f, forward)) {
        to = span->first;
        what = span->reason + " frames " + std::to_string(span->first) + "-" + std::to_string(span->last);
      }
      break;
    case NavTarget::kGap:
      to = forward ? s.NextGap(f) : s.PrevGap(f);
      if (to) what = "tracking gap at frame " + std::to_string(*to);
      break;
    case NavTarget::kFlag:
      if (auto flag = NextFlag(OpenReviewQueue(app), f, forward)) {
        to = flag->first;
        what = AnomalyTypeLabel(flag->type) + " at frame " + std::to_string(flag->first);
      } else {
        app.Flash("no open flags (Review: Run check)");
        return false;
      }
      break;
  }
  if (!to) {
    app.Flash(std::string("no ") + Noun(target) + (forward ? " after" : " before") + " this frame");
    return false;
  }
  GoToFrame(app, *to);
  app.Flash(what, 3.0);
  return true;
}

}  // namespace twinlabel::ui
