#include "app/progress.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace twinlabel::app {

ProgressPrinter::ProgressPrinter(const Job& job, std::string label)
    : job_(job), label_(std::move(label)), tty_(isatty(STDERR_FILENO) != 0), thread_([this] { Loop(); }) {}

ProgressPrinter::~ProgressPrinter() { Stop(); }

void ProgressPrinter::Stop() {
  if (stop_.exchange(true)) return;
  if (thread_.joinable()) thread_.join();
}

void ProgressPrinter::Loop() {
  using clock = std::chrono::steady_clock;
  auto last_line = clock::now();
  bool printed = false;
  auto print = [&](bool final_line) {
    const double p = job_.progress();
    const long long done = static_cast<long long>(job_.done()), total = static_cast<long long>(job_.total());
    if (tty_) {
      const int width = 30, filled = static_cast<int>(p * width + 0.5);
      std::fprintf(stderr, "\r%s [%.*s%*s] %5.1f%% %lld/%lld %s", label_.c_str(), filled,
                   "##############################", width - filled, "", 100 * p, done, total,
                   job_.status_text().c_str());
      if (final_line) std::fputc('\n', stderr);
    } else {
      std::fprintf(stderr, "%s: %.1f%% (%lld/%lld) %s\n", label_.c_str(), 100 * p, done, total,
                   job_.status_text().c_str());
    }
    std::fflush(stderr);
    printed = true;
  };
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(tty_ ? 100 : 200));
    if (tty_) {
      print(false);
    } else if (clock::now() - last_line > std::chrono::seconds(3)) {
      print(false);
      last_line = clock::now();
    }
  }
  if (printed || tty_) print(true);
}

}  // namespace twinlabel::app
