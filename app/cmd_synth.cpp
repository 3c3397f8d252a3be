#include "app/command.h"

namespace twinlabel::app {

void SetupSynth(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("synth"); };
}

}  // namespace twinlabel::app
