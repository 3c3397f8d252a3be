#pragma once
// Runs another program as a child process (POSIX): its stdout and stderr are read line by line and handed to a
// callback, and a cancel request ends it (SIGTERM to its process group, SIGKILL after a grace period). The child
// also gets SIGTERM when this process dies, so a killed twinlabel leaves no trainer running.
#include <functional>
#include <string>
#include <vector>

#include "core/status.h"

namespace twinlabel {

struct ChildProcessOptions {
  std::string working_dir;              // empty = this process's
  double kill_grace_s = 3.0;            // after SIGTERM on cancel, wait this long before SIGKILL
  bool Check() const { return kill_grace_s >= 0; }
};

struct ChildProcessResult {
  int exit_code = -1;     // the child's exit status; -1 when it was ended by a signal
  int signal = 0;         // the signal that ended it, 0 when it exited
  bool cancelled = false;  // ended because should_cancel returned true
};

// Gets one line of the child's output (without the newline) and which stream it came on.
using ChildLineCallback = std::function<void(const std::string& line, bool is_stderr)>;

// Runs argv[0] (a path; no PATH search) with argv. on_line gets every line the child writes on stdout or stderr,
// on the calling thread. should_cancel is polled about every 100 ms. Fails when the program cannot be started; a
// non-zero exit is a result, not a failure.
StatusOr<ChildProcessResult> RunChildProcess(const std::vector<std::string>& argv, const ChildLineCallback& on_line,
                                             const std::function<bool()>& should_cancel,
                                             const ChildProcessOptions& options = {});

}  // namespace twinlabel
