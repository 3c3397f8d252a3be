#include "core/child_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace twinlabel {
namespace {

using Clock = std::chrono::steady_clock;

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

// The descriptors of one child: what it gets as stdin, stdout, stderr, and the parent's read ends (-1 for a stream
// that goes to a file). All close-on-exec in the parent.
struct ChildFds {
  int in = -1;
  int out_write = -1, err_write = -1;
  int out_read = -1, err_read = -1;
  int exec_read = -1, exec_write = -1;  // the child reports a failed exec here
  void CloseAll() {
    for (int* fd : {&in, &out_write, &err_write, &out_read, &err_read, &exec_read, &exec_write}) {
      if (*fd >= 0) ::close(*fd);
      *fd = -1;
    }
  }
};

Status ErrnoError(const std::string& what) { return Status::Error(what + ": " + std::strerror(errno)); }

// A pipe (read into `read_end`) or, when `path` is given, a file for one output stream.
Status OpenOutput(const std::string& path, int* write_end, int* read_end) {
  if (!path.empty()) {
    *write_end = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (*write_end < 0) return ErrnoError("cannot write the child's output to " + path);
    return Status::Ok();
  }
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) return ErrnoError("pipe");
  *read_end = p[0];
  *write_end = p[1];
  return Status::Ok();
}

double CpuSeconds(const struct rusage& r) {
  return static_cast<double>(r.ru_utime.tv_sec + r.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
}

// Cancel handling: SIGTERM to the group once should_cancel says so, SIGKILL after the grace period.
class Canceller {
 public:
  Canceller(pid_t pid, const std::function<bool()>& should_cancel, double grace_s)
      : pid_(pid), should_cancel_(should_cancel), grace_s_(grace_s) {}
  void Poll() {
    if (!cancelled_ && should_cancel_ && should_cancel_()) {
      cancelled_ = true;
      ::kill(-pid_, SIGTERM);
      term_sent_ = Clock::now();
    }
    if (cancelled_ && !killed_ && std::chrono::duration<double>(Clock::now() - term_sent_).count() > grace_s_) {
      ::kill(-pid_, SIGKILL);
      killed_ = true;
    }
  }
  bool cancelled() const { return cancelled_; }

 private:
  pid_t pid_;
  const std::function<bool()>& should_cancel_;
  double grace_s_;
  bool cancelled_ = false, killed_ = false;
  Clock::time_point term_sent_{};
};

}  // namespace

StatusOr<ChildProcessResult> RunChildProcess(const std::vector<std::string>& argv, const ChildLineCallback& on_line,
                                             const std::function<bool()>& should_cancel,
                                             const ChildProcessOptions& options) {
  if (argv.empty() || argv[0].empty()) return Status::Error("no program to run");
  if (!options.Check()) return Status::Error("child process options: kill_grace_s must be >= 0");
  if (::access(argv[0].c_str(), X_OK) != 0)
    return Status::Error("cannot run " + argv[0] + ": " + std::strerror(errno));
  ChildFds fds;
  Status opened = [&]() -> Status {
    fds.in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (fds.in < 0) return ErrnoError("/dev/null");
    if (Status s = OpenOutput(options.stdout_path, &fds.out_write, &fds.out_read); !s.ok()) return s;
    if (Status s = OpenOutput(options.stderr_path, &fds.err_write, &fds.err_read); !s.ok()) return s;
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) return ErrnoError("pipe");
    fds.exec_read = p[0];
    fds.exec_write = p[1];
    return Status::Ok();
  }();
  if (!opened.ok()) {
    fds.CloseAll();
    return opened;
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto start = Clock::now();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    fds.CloseAll();
    return ErrnoError("fork");
  }
  if (pid == 0) {
    // The child: its own process group (a terminal's Ctrl+C reaches the parent, which ends the child), a signal when
    // the parent dies, stdin from /dev/null, stdout/stderr into the pipes or files (dup2 clears close-on-exec).
    // Only async-signal-safe calls until exec.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, options.parent_death_signal);
    if (::getppid() != parent) ::_exit(127);
    ::dup2(fds.in, STDIN_FILENO);
    ::dup2(fds.out_write, STDOUT_FILENO);
    ::dup2(fds.err_write, STDERR_FILENO);
    if (!options.working_dir.empty() && ::chdir(options.working_dir.c_str()) != 0) {
      const int e = errno;
      (void)!::write(fds.exec_write, &e, sizeof e);
      ::_exit(127);
    }
    ::execv(args[0], args.data());
    const int e = errno;
    (void)!::write(fds.exec_write, &e, sizeof e);
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here, so the group exists before any kill below
  for (int* fd : {&fds.in, &fds.out_write, &fds.err_write, &fds.exec_write}) {
    ::close(*fd);
    *fd = -1;
  }
  int exec_errno = 0;
  const bool exec_failed = ::read(fds.exec_read, &exec_errno, sizeof exec_errno) == sizeof exec_errno;
  if (exec_failed) {
    fds.CloseAll();
    ::waitpid(pid, nullptr, 0);
    return Status::Error("cannot run " + argv[0] + ": " + std::strerror(exec_errno));
  }

  ChildProcessResult result;
  Canceller canceller(pid, should_cancel, options.kill_grace_s);
  LineBuffer out_lines, err_lines;
  pollfd polled[2] = {{fds.out_read, POLLIN, 0}, {fds.err_read, POLLIN, 0}};
  int open_streams = (fds.out_read >= 0 ? 1 : 0) + (fds.err_read >= 0 ? 1 : 0);
  char buf[4096];
  while (open_streams > 0) {
    canceller.Poll();
    const int ready = ::poll(polled, 2, 100);  // entries with fd -1 are ignored
    if (ready < 0 && errno != EINTR) break;
    for (int i = 0; i < 2 && ready > 0; ++i) {
      if (polled[i].fd < 0 || !(polled[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(polled[i].fd, buf, sizeof buf);
      if (n > 0) {
        (i == 0 ? out_lines : err_lines).Feed(buf, static_cast<size_t>(n), i == 1, on_line);
      } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        polled[i].fd = -1;
        --open_streams;
      }
    }
  }
  fds.CloseAll();
  out_lines.Flush(false, on_line);
  err_lines.Flush(true, on_line);
  int status = 0;
  struct rusage usage {};
  while (true) {
    // Without a cancel to watch, block; else look every 20 ms.
    const pid_t done = ::wait4(pid, &status, should_cancel ? WNOHANG : 0, &usage);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) break;
    if (done == 0) {
      canceller.Poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  result.cancelled = canceller.cancelled();
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.cpu_seconds = CpuSeconds(usage);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  // Whatever the child left running in its group (a grandchild) ends with it.
  if (result.cancelled) ::kill(-pid, SIGKILL);
  return result;
}

}  // namespace twinlabel
