#include "core/child_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace twinlabel {
namespace {

// Splits what arrived on one stream into lines.
struct LineBuffer {
  std::string pending;
  void Feed(const char* data, size_t n, bool is_stderr,
            const std::function<void(const std::string&, bool)>& on_line) {
    pending.append(data, n);
    size_t start = 0;
    for (size_t nl; (nl = pending.find('\n', start)) != std::string::npos; start = nl + 1) {
      std::string line = pending.substr(start, nl - start);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (on_line) on_line(line, is_stderr);
    }
    pending.erase(0, start);
  }
  void Flush(bool is_stderr, const std::function<void(const std::string&, bool)>& on_line) {
    if (!pending.empty() && on_line) on_line(pending, is_stderr);
    pending.clear();
  }
};

}  // namespace

StatusOr<ChildProcessResult> RunChildProcess(const std::vector<std::string>& argv, const ChildLineCallback& on_line,
                                             const std::function<bool()>& should_cancel,
                                             const ChildProcessOptions& options) {
  if (argv.empty() || argv[0].empty()) return Status::Error("no program to run");
  if (!options.Check()) return Status::Error("child process options: kill_grace_s must be >= 0");
  if (::access(argv[0].c_str(), X_OK) != 0)
    return Status::Error("cannot run " + argv[0] + ": " + std::strerror(errno));
  int out_pipe[2], err_pipe[2], exec_pipe[2];
  if (::pipe(out_pipe) != 0) return Status::Error(std::string("pipe: ") + std::strerror(errno));
  if (::pipe(err_pipe) != 0) {
    ::close(out_pipe[0]), ::close(out_pipe[1]);
    return Status::Error(std::string("pipe: ") + std::strerror(errno));
  }
  if (::pipe2(exec_pipe, O_CLOEXEC) != 0) {
    ::close(out_pipe[0]), ::close(out_pipe[1]), ::close(err_pipe[0]), ::close(err_pipe[1]);
    return Status::Error(std::string("pipe: ") + std::strerror(errno));
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) return Status::Error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    // The child: its own process group (a terminal's Ctrl+C reaches the parent, which ends the child), SIGTERM
    // when the parent dies, stdout/stderr into the pipes. Only async-signal-safe calls until exec.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    ::dup2(out_pipe[1], STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::close(out_pipe[0]), ::close(out_pipe[1]), ::close(err_pipe[0]), ::close(err_pipe[1]);
    ::close(exec_pipe[0]);
    if (!options.working_dir.empty() && ::chdir(options.working_dir.c_str()) != 0) {
      const int e = errno;
      (void)!::write(exec_pipe[1], &e, sizeof e);
      ::_exit(127);
    }
    ::execv(args[0], args.data());
    const int e = errno;
    (void)!::write(exec_pipe[1], &e, sizeof e);
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here, so the group exists before any kill below
  ::close(out_pipe[1]), ::close(err_pipe[1]), ::close(exec_pipe[1]);
  int exec_errno = 0;
  const bool exec_failed = ::read(exec_pipe[0], &exec_errno, sizeof exec_errno) == sizeof exec_errno;
  ::close(exec_pipe[0]);
  if (exec_failed) {
    ::close(out_pipe[0]), ::close(err_pipe[0]);
    ::waitpid(pid, nullptr, 0);
    return Status::Error("cannot run " + argv[0] + ": " + std::strerror(exec_errno));
  }

  ChildProcessResult result;
  LineBuffer out_lines, err_lines;
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_streams = 2;
  using Clock = std::chrono::steady_clock;
  Clock::time_point term_sent{};
  bool killed = false;
  char buf[4096];
  while (open_streams > 0) {
    if (!result.cancelled && should_cancel && should_cancel()) {
      result.cancelled = true;
      ::kill(-pid, SIGTERM);
      term_sent = Clock::now();
    }
    if (result.cancelled && !killed &&
        std::chrono::duration<double>(Clock::now() - term_sent).count() > options.kill_grace_s) {
      ::kill(-pid, SIGKILL);
      killed = true;
    }
    const int ready = ::poll(fds, 2, 100);
    if (ready < 0 && errno != EINTR) break;
    for (int i = 0; i < 2 && ready > 0; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        (i == 0 ? out_lines : err_lines).Feed(buf, static_cast<size_t>(n), i == 1, on_line);
      } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_streams;
      }
    }
  }
  for (pollfd& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  out_lines.Flush(false, on_line);
  err_lines.Flush(true, on_line);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  // Whatever the child left running in its group (a grandchild) ends with it.
  if (result.cancelled) ::kill(-pid, SIGKILL);
  return result;
}

}  // namespace twinlabel
