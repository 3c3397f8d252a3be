#include "app/command.h"

namespace twinlabel::app {

void SetupPoses(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("poses"); };
}

}  // namespace twinlabel::app
