#include "app/batch_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <deque>
#include <map>

namespace twinlabel::app {
namespace {

using Clock = std::chrono::steady_clock;

std::string SelfExecutable() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string("twinlabel");
}

// Starts one command; returns its pid, or -1.
pid_t Start(const std::string& exe, const ChildCommand& command) {
  std::vector<std::string> args;
  args.push_back(exe);
  args.insert(args.end(), command.args.begin(), command.args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int out = ::open(command.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err = ::open(command.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t parent = ::getpid();
  pid_t pid = (out >= 0 && err >= 0 && in >= 0) ? ::fork() : -1;
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    ::dup2(in, STDIN_FILENO);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  for (int fd : {out, err, in})
    if (fd >= 0) ::close(fd);
  return pid;
}

double CpuSeconds(const struct rusage& r) {
  return static_cast<double>(r.ru_utime.tv_sec + r.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
}

}  // namespace

void RunUnits(const std::vector<std::vector<ChildCommand>>& units, int jobs,
              const std::function<void(size_t, const UnitOutcome&)>& finished) {
  const std::string exe = SelfExecutable();
  struct Running {
    size_t unit = 0;
    size_t command = 0;
    Clock::time_point start;
    UnitOutcome outcome;
  };
  std::map<pid_t, Running> running;
  std::deque<size_t> pending;
  for (size_t i = 0; i < units.size(); ++i) pending.push_back(i);
  // Starts command `r.command` of its unit; false (and the unit finished) when it cannot start.
  auto launch = [&](Running r) {
    const pid_t pid = Start(exe, units[r.unit][r.command]);
    if (pid > 0) {
      running.emplace(pid, std::move(r));
      return;
    }
    r.outcome.exit_code = -1;
    r.outcome.wall_seconds = std::chrono::duration<double>(Clock::now() - r.start).count();
    finished(r.unit, r.outcome);
  };
  while (!pending.empty() || !running.empty()) {
    while (!pending.empty() && static_cast<int>(running.size()) < std::max(1, jobs)) {
      Running r;
      r.unit = pending.front();
      r.start = Clock::now();
      pending.pop_front();
      if (units[r.unit].empty()) {
        finished(r.unit, r.outcome);
        continue;
      }
      launch(std::move(r));
    }
    if (running.empty()) continue;
    int status = 0;
    struct rusage usage {};
    const pid_t pid = ::wait4(-1, &status, 0, &usage);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;  // no children left that we know of
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    Running r = std::move(it->second);
    running.erase(it);
    r.outcome.cpu_seconds += CpuSeconds(usage);
    r.outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (r.outcome.exit_code == 0) ++r.outcome.commands_run;
    if (r.outcome.exit_code == 0 && r.command + 1 < units[r.unit].size()) {
      ++r.command;
      launch(std::move(r));
      continue;
    }
    r.outcome.wall_seconds = std::chrono::duration<double>(Clock::now() - r.start).count();
    finished(r.unit, r.outcome);
  }
}

}  // namespace twinlabel::app
