#include "app/command.h"

namespace twinlabel::app {

void SetupFrame(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("frame"); };
}

}  // namespace twinlabel::app
