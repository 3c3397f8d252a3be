#pragma once
// Schedules the work units of `twinlabel batch`: child processes of this same executable, at most `jobs` units at a
// time. A unit is a list of commands run one after another (it stops at the first that fails); each command's
// stdout and stderr go to files. The processes are run by core/child_process.h, so they die with the batch process
// (even by kill -9) and a rerun never races a leftover child on the same project.
#include <functional>
#include <string>
#include <vector>

namespace twinlabel::app {

struct ChildCommand {
  std::vector<std::string> args;  // arguments after the executable, e.g. {"track", "p.twinlabel", "--json"}
  std::string stdout_path;
  std::string stderr_path;
};

struct UnitOutcome {
  int exit_code = 0;        // of the last command run; -1: killed by a signal or could not start
  size_t commands_run = 0;  // commands that exited 0
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;  // user + system of its processes
};

// Runs `units` (each a list of commands) with up to `jobs` units at once; `finished(i, outcome)` is called in this
// thread as each unit ends, in completion order.
void RunUnits(const std::vector<std::vector<ChildCommand>>& units, int jobs,
              const std::function<void(size_t, const UnitOutcome&)>& finished);

}  // namespace twinlabel::app
