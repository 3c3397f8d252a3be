#pragma once
// Progress of a long command on stderr: a redrawn bar when stderr is a terminal, else a line every few seconds.
#include <atomic>
#include <thread>

#include "core/job.h"

namespace twinlabel::app {

class ProgressPrinter {
 public:
  // Starts printing `job`'s progress under `label` until Stop() or destruction.
  ProgressPrinter(const Job& job, std::string label);
  ~ProgressPrinter();
  void Stop();

 private:
  void Loop();
  const Job& job_;
  std::string label_;
  std::atomic<bool> stop_{false};
  bool tty_ = false;
  std::thread thread_;
};

}  // namespace twinlabel::app
