// Running another program (core/child_process.h): its stdout and stderr lines arrive separately, its exit status
// comes back, a cancel ends it (and what it started) promptly, and a program that cannot run is an error.
#include "core/child_process.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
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

TEST(ChildProcess, AProgramThatCannotRunIsAnError) {
  auto r = RunChildProcess({"/nonexistent/python3", "x.py"}, {}, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("/nonexistent/python3"), std::string::npos);
  EXPECT_FALSE(RunChildProcess({}, {}, {}).ok());
}

}  // namespace
}  // namespace twinlabel
