#include "app/command.h"

namespace twinlabel::app {

void SetupExport(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("export"); };
}

}  // namespace twinlabel::app
