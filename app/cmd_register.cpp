#include "app/command.h"

namespace twinlabel::app {

void SetupRegister(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("register"); };
}

}  // namespace twinlabel::app
