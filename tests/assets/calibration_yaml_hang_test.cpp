// Calibration files on which OpenCV 4.6's YAML parser never returns (issue 12, found by fuzz_calibration). Each
// load runs in a forked child with a time limit, so without the guard the test fails ("hung") instead of hanging.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "assets/calibration_io.h"
#include "assets/yaml_guard.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {


// How a load in a child ended.
enum class Outcome { kLoaded, kRefused, kHung, kCrashed };

// Loads `path` in a child process; kHung when it has not returned after `limit`. `message` gets the error text
// (first 1000 bytes) of a refused load.
Outcome LoadInChild(const std::string& path, std::chrono::seconds limit, std::string* message) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return Outcome::kCrashed;
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipe_fds[0]);
    auto calibration = LoadCalibration(path);
    const std::string text = calibration.ok() ? "" : calibration.status().message().substr(0, 1000);
    if (!text.empty() && write(pipe_fds[1], text.data(), text.size()) < 0) _exit(3);
    _exit(calibration.ok() ? 0 : 1);
  }
  close(pipe_fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + limit;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      close(pipe_fds[0]);
      return Outcome::kHung;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  char buffer[1024];
  const ssize_t n = read(pipe_fds[0], buffer, sizeof(buffer));
  close(pipe_fds[0]);
  if (message) *message = n > 0 ? std::string(buffer, n) : "";
  if (!WIFEXITED(status) || WEXITSTATUS(status) > 1) return Outcome::kCrashed;
  return WEXITSTATUS(status) == 0 ? Outcome::kLoaded : Outcome::kRefused;
}

class CalibrationYamlHang : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& content) { return dir_.Write(name, content); }
  testing::TempDir dir_{"yaml-hang"};
};

// The 167 bytes libFuzzer found (build-fuzz/findings/fuzz_calibration/timeout-5a00352..., without its selector byte):
// an indented first line, then a column-0 line with ", -". OpenCV 4.6 spins in YAMLParser::parse for ever.
const char kFuzzReproducer[] =
    " - x\n"
    "0i, - x\n"
    "\x90\xdb@:\xff\xff\xff\xff--\n"
    "image_width: 128\n"
    "image_height: 96\n"
    "camera_matrix: !!opencv-matrix\n"
    "   rows: 3\n"
    "   col: s3\n"
    "   dt: d\n"
    "   data: [ 1.0880000000000000e+0\xff"
    "0.4: \xff\xff\xff\xff"
    "0.4: ";

TEST_F(CalibrationYamlHang, LayoutsThatHangOpenCvAreRefusedQuickly) {
  struct Case {
    std::string name, content, expect;
  };
  // Each case must reach OpenCV's parser: a "%YAML" directive or a "key:" line makes the reader take it for YAML.
  const std::string d = "%YAML:1.0\n";
  const Case cases[] = {
      {"fuzz_reproducer.yaml", std::string(kFuzzReproducer, sizeof(kFuzzReproducer) - 1), "indented (line 1)"},
      // Reduced by delta debugging from the reproducer: an indented first collection, then ", -" or ": -" in
      // column 0, then any line.
      {"reduced.yaml", d + " -x\ni, -\nA", "indented (line 2)"},
      {"indented_map.yaml", d + " a: 1\ni, -\nA", "indented (line 2)"},
      {"indented_colon.yaml", d + " -x\ni: -\nA", "indented (line 2)"},
      // The document-marker family, found by a random token search over OpenCV's parser (docs/reliability.md).
      {"dots_then_item.yaml", "a: 1\n...- : !!opencv-matrix\n#][x  ", "marker (line 2)"},
      {"start_then_dots.yaml", d + "---...- 2\n##", "marker (line 2)"},
      {"second_document.yaml", d + "- 2\n...- 2\n!!opencv-matrix,x}'-- 2\n||} ", "marker (line 3)"},
      {"dashes.yaml", d + "-----a: 1\n-?\"- ]>- 2\n!!opencv-matrix: ", "marker (line 2)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::string message;
    const Outcome outcome = LoadInChild(Write(c.name, c.content), std::chrono::seconds(20), &message);
    ASSERT_NE(outcome, Outcome::kHung) << "the calibration reader did not return within 20 s";
    ASSERT_EQ(outcome, Outcome::kRefused);
    EXPECT_NE(message.find(c.expect), std::string::npos) << message;
  }
}

TEST_F(CalibrationYamlHang, UsualLayoutsStillLoad) {
  const std::string body = "image_width: 640\nimage_height: 512\ncamera_matrix: !!opencv-matrix\n  rows: 3\n"
                           "  cols: 3\n  dt: d\n  data: [500, 0, 320, 0, 500, 256, 0, 0, 1]\n";
  const std::string layouts[] = {
      "%YAML:1.0\n---\n" + body,                      // what OpenCV writes
      body,                                           // ROS: no directive
      "%YAML:1.0\n---\n# written by hand\n\n" + body,
      "\xEF\xBB\xBF" + body,                          // a byte-order mark
      "%YAML:1.0\r\n---\r\n# a comment with --- and ...\r\n" + body,
  };
  int i = 0;
  for (const std::string& text : layouts) {
    SCOPED_TRACE(i);
    auto calibration = LoadCalibration(Write("ok" + std::to_string(i++) + ".yaml", text));
    ASSERT_TRUE(calibration.ok()) << calibration.status().message();
    EXPECT_EQ(calibration->left.width, 640);
    EXPECT_DOUBLE_EQ(calibration->left.fx, 500.0);
  }
}

TEST(YamlGuard, RefusesSecondDocumentsAndIndentedStartsOnly) {
  EXPECT_TRUE(CheckYamlLayoutForOpenCv("a: 1\nb:\n  - 2\n  - 3\n").ok());
  EXPECT_TRUE(CheckYamlLayoutForOpenCv("\n\n   \n# c\n---\na: 1\n").ok());
  EXPECT_TRUE(CheckYamlLayoutForOpenCv("a: \"x --- y ... z\"\n").ok());  // markers only count at a line start
  EXPECT_FALSE(CheckYamlLayoutForOpenCv("---\na: 1\n---\nb: 2\n").ok());
  EXPECT_FALSE(CheckYamlLayoutForOpenCv("a: 1\n...\n").ok());
  EXPECT_FALSE(CheckYamlLayoutForOpenCv("\ta: 1\n").ok());
  EXPECT_FALSE(CheckYamlLayoutForOpenCv("a: 1\n---\n").ok());
  const Status s = CheckYamlLayoutForOpenCv("# c\n\n  - x\n");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("line 3"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace twinlabel
