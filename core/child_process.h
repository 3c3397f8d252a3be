#pragma once
// Runs another program as a child process (POSIX), for `twinlabel train` (the trainer) and `twinlabel batch` (one
// `twinlabel` child per project). Its stdout and stderr are read line by line and handed to a callback, or written
// to files; its stdin is /dev/null. It runs in its own process group; a cancel request ends it (SIGTERM to the group,
// SIGKILL after a grace period). It gets a signal when the calling thread's process dies, even by kill -9, so that a
// killed twinlabel leaves no child running (Linux PR_SET_PDEATHSIG: the signal comes when the *thread* that started
// the child ends, so call this from a thread that lives until the child has ended, as a blocking call does).
// Every descriptor the parent opens for a child is close-on-exec, so children started at once from several threads
// never hold each other's pipes open.
#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "core/status.h"

namespace twinlabel {

struct ChildProcessOptions {
  std::string working_dir;              // empty = this process's
  double kill_grace_s = 3.0;            // after SIGTERM on cancel, wait this long before SIGKILL
  // When not empty, the stream goes to this file (created or truncated) instead of the line callback.
  std::string stdout_path;
  std::string stderr_path;
  int parent_death_signal = SIGTERM;    // sent to the child when this process dies
  bool Check() const { return kill_grace_s >= 0 && parent_death_signal > 0; }
};

struct ChildProcessResult {
  int exit_code = -1;     // the child's exit status; -1 when it was ended by a signal
  int signal = 0;         // the signal that ended it, 0 when it exited
  bool cancelled = false;  // ended because should_cancel returned true
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;  // user + system time of the child and the descendants it waited for
};

// Gets one line of the child's output (without the newline) and which stream it came on.
using ChildLineCallback = std::function<void(const std::string& line, bool is_stderr)>;

// Runs argv[0] (a path; no PATH search) with argv and waits for it to end. on_line gets every line the child writes
// on a stream not sent to a file, on the calling thread. should_cancel (optional) is polled about every 100 ms.
// Fails when the program cannot be started or an output file cannot be made (naming it); a non-zero exit is a
// result, not a failure.
StatusOr<ChildProcessResult> RunChildProcess(const std::vector<std::string>& argv, const ChildLineCallback& on_line,
                                             const std::function<bool()>& should_cancel,
                                             const ChildProcessOptions& options = {});

}  // namespace twinlabel
