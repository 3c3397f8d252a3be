#include "app/command.h"

namespace twinlabel::app {

void SetupTrack(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("track"); };
}

}  // namespace twinlabel::app
