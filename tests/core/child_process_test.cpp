// Running another program (core/child_process.h): its stdout and stderr lines arrive separately, its exit status
// comes back, a cancel ends it (and what it started) promptly, and a program that cannot run is an error.
#include "core/child_process.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace twinlabel {
namespace {

TEST(ChildProcess, LinesOfBothStreamsAndTheExitStatus) {
  std::vector<std::string> out, err;
  auto r = RunChildProcess({"/bin/sh", "-c", "echo one; echo two >&2; printf 'no newline'; exit 3"},
                           [&](const std::string& line, bool is_stderr) { (is_stderr ? err : out).push_back(line); },
                           {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->exit_code, 3);
  EXPECT_EQ(r->signal, 0);
  EXPECT_FALSE(r->cancelled);
  EXPECT_EQ(out, (std::vector<std::string>{"one", "no newline"}));
  EXPECT_EQ(err, (std::vector<std::string>{"two"}));
}

TEST(ChildProcess, CancelEndsTheChildAndItsChildren) {
  const auto t0 = std::chrono::steady_clock::now();
  int polls = 0;
  ChildProcessOptions options;
  options.kill_grace_s = 0.5;
  // The shell ignores SIGTERM and waits on a grandchild: SIGKILL to the group after the grace period ends both.
  auto r = RunChildProcess({"/bin/sh", "-c", "trap '' TERM; echo started; sleep 30; echo never"},
                           [](const std::string&, bool) {}, [&] { return ++polls > 3; }, options);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->cancelled);
  EXPECT_NE(r->signal, 0);
  EXPECT_LT(s, 5.0);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(ChildProcess, StreamsToFilesStdinEmptyAndCpuTime) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("twinlabel_child_files_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  ChildProcessOptions options;
  options.stdout_path = dir + "/out.txt";
  options.stderr_path = dir + "/err.txt";
  int lines = 0;
  // Reads stdin (empty: /dev/null), burns a little CPU, writes to both streams.
  auto r = RunChildProcess({"/bin/sh", "-c", "cat; i=0; while [ $i -lt 20000 ]; do i=$((i+1)); done; "
                                             "echo out; echo err >&2; exit 4"},
                           [&](const std::string&, bool) { ++lines; }, {}, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->exit_code, 4);
  EXPECT_EQ(lines, 0) << "streams sent to files do not reach the callback";
  EXPECT_EQ(Slurp(options.stdout_path), "out\n");
  EXPECT_EQ(Slurp(options.stderr_path), "err\n");
  EXPECT_GT(r->cpu_seconds, 0.0);
  EXPECT_GE(r->wall_seconds, r->cpu_seconds * 0.5);
  options.stdout_path = dir + "/no/such/dir/out.txt";
  auto bad = RunChildProcess({"/bin/true"}, {}, {}, options);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("no/such/dir/out.txt"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(ChildProcess, AChildInheritsNoDescriptorOfAnotherRunningChild) {
  // While one child runs (its pipes open in this process), a second child started from another thread holds the
  // same descriptors as one started alone: a leaked pipe end would keep the first call from seeing its child's end
  // of output. (Both may hold descriptors the test runner left open, so compare the two.)
  auto list_fds = [] {
    std::vector<std::string> fds;
    auto r = RunChildProcess({"/bin/sh", "-c", "ls /proc/$$/fd"}, [&](const std::string& line, bool is_stderr) {
      if (!is_stderr) fds.push_back(line);
    }, {});
    EXPECT_TRUE(r.ok());
    return fds;
  };
  const std::vector<std::string> alone = list_fds();
  ASSERT_GE(alone.size(), 3u);
  std::thread first([] { (void)RunChildProcess({"/bin/sh", "-c", "sleep 1"}, {}, {}); });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::vector<std::string> beside = list_fds();
  first.join();
  EXPECT_EQ(beside, alone);
}

TEST(ChildProcess, AProgramThatCannotRunIsAnError) {
  auto r = RunChildProcess({"/nonexistent/python3", "x.py"}, {}, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("/nonexistent/python3"), std::string::npos);
  EXPECT_FALSE(RunChildProcess({}, {}, {}).ok());
}

}  // namespace
}  // namespace twinlabel
