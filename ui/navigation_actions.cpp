#include "ui/navigation_actions.h"

#include "ui/panels.h"

namespace twinlabel::ui {

bool Navigate(AppState& app, NavTarget target, bool forward) {
  if (!app.session) return false;
  StatusOr<NavigationStep> step = FindNavigationStep(*app.session, target, forward);
  if (!app.Report(step.status())) return false;
  if (!step->frame) {
    app.Flash(step->message);
    return false;
  }
  GoToFrame(app, *step->frame);
  app.Flash(step->message, 3.0);
  return true;
}

}  // namespace twinlabel::ui
