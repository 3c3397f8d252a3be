#include "app/command.h"

namespace twinlabel::app {

void SetupCheck(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("check"); };
}

}  // namespace twinlabel::app
