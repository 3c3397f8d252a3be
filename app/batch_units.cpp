#include "app/batch_units.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <mutex>
#include <thread>
#include <utility>

#include "core/child_process.h"

namespace twinlabel::app {
namespace {

using Clock = std::chrono::steady_clock;

std::string SelfExecutable() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string("twinlabel");
}

// Runs one unit's commands in order, stopping at the first that does not exit 0.
UnitOutcome RunUnit(const std::string& exe, const std::vector<ChildCommand>& commands) {
  UnitOutcome outcome;
  const auto start = Clock::now();
  for (const ChildCommand& c : commands) {
    std::vector<std::string> argv = {exe};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    ChildProcessOptions options;
    options.stdout_path = c.stdout_path;
    options.stderr_path = c.stderr_path;
    options.parent_death_signal = SIGKILL;  // a project's writes are transactions: nothing to shut down cleanly
    StatusOr<ChildProcessResult> r = RunChildProcess(argv, {}, {}, options);
    if (!r.ok()) {
      outcome.exit_code = -1;
      break;
    }
    outcome.cpu_seconds += r->cpu_seconds;
    outcome.exit_code = r->exit_code;
    if (outcome.exit_code != 0) break;
    ++outcome.commands_run;
  }
  outcome.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return outcome;
}

}  // namespace

void RunUnits(const std::vector<std::vector<ChildCommand>>& units, int jobs,
              const std::function<void(size_t, const UnitOutcome&)>& finished) {
  if (units.empty()) return;
  const std::string exe = SelfExecutable();
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<std::pair<size_t, UnitOutcome>> done;
  // Each worker runs whole units, one blocking child at a time, so it outlives every child it starts (the children's
  // parent-death signal is tied to the thread that started them).
  auto worker = [&] {
    for (size_t i; (i = next.fetch_add(1)) < units.size();) {
      UnitOutcome outcome = RunUnit(exe, units[i]);
      std::lock_guard<std::mutex> lock(mutex);
      done.emplace_back(i, std::move(outcome));
      ready.notify_one();
    }
  };
  const size_t workers = std::min(units.size(), static_cast<size_t>(std::max(1, jobs)));
  std::vector<std::thread> threads;
  for (size_t i = 0; i < workers; ++i) threads.emplace_back(worker);
  for (size_t reported = 0; reported < units.size(); ++reported) {
    std::unique_lock<std::mutex> lock(mutex);
    ready.wait(lock, [&] { return !done.empty(); });
    std::pair<size_t, UnitOutcome> d = std::move(done.front());
    done.pop_front();
    lock.unlock();
    finished(d.first, d.second);
  }
  for (std::thread& t : threads) t.join();
}

}  // namespace twinlabel::app
